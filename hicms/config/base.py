"""The machinery of the typed configuration: the named error, where the project's files are, and
``build``, which turns a composed node into a checked dataclass (a typo or a bad value fails before any work
starts, with an error that names the key path and the value)."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import types
import typing
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from hicms.errors import HicmsError

CONF_DIR = Path(__file__).resolve().parent.parent.parent / "conf"
DATA_DIR = Path(__file__).resolve().parent.parent / "data"
MISSION_TYPES = ("CM", "OM", "NM")
MAX_ALTITUDE_KM = 100_000.0
# the sun's almanac formula (hicms.physics.sun) holds to about 0.01 deg within these years
EPOCH_YEARS = (1950, 2100)


class ConfigError(HicmsError):
    """A configuration value that cannot be used; the message names the key path and the value."""


def resolve_data_path(name: str) -> Path:
    """A path as given if it exists (absolute or from the working directory), else under hicms/data."""
    path = Path(name)
    if path.is_absolute() or path.exists():
        return path
    return DATA_DIR / path


def file_digest(name: str) -> str | None:
    """The SHA-256 of an input file's contents (found as ``resolve_data_path`` finds it), None when there is no
    such file (the step that reads it names it): identities hold a file by its contents, not its path."""
    path = resolve_data_path(name)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def require(ok: bool, path: str, value: Any, why: str) -> None:
    if not ok:
        raise ConfigError(f"{path}={value!r}: {why}")


def integer_key(cfg: Any, key: str, minimum: int | None = None) -> int:
    """An integer setting read from the composed configuration by its dotted ``key``, checked the way typed
    sections are (a whole float is its integer; ``2.5`` or ``"two"`` is an error naming the key), so that
    untyped run settings (seeds, episode counts) are never silently truncated by ``int()``."""
    value = OmegaConf.select(cfg, key, default=None)
    if value is None:
        raise ConfigError(f"{key}: missing required key")
    number = _coerce(int, value, key)
    if minimum is not None:
        require(
            number >= minimum,
            key,
            value,
            "must be a positive count" if minimum == 1 else f"must be >= {minimum}",
        )
    return number


def to_container(node: Any) -> Any:
    if isinstance(node, DictConfig | ListConfig):
        return OmegaConf.to_container(node, resolve=True)
    return node


def build(cls: type, data: Any, path: str):
    """Instantiate dataclass ``cls`` from a mapping, recursively; unknown or missing keys are errors."""
    data = to_container(data)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}={data!r}: expected a mapping for {cls.__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"{path}.{unknown[0]}: unknown key (known: {', '.join(sorted(names))})")
    kwargs = {}
    for f in dataclasses.fields(cls):
        sub = f"{path}.{f.name}" if path else f.name
        if f.name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{sub}: missing required key")
            continue
        kwargs[f.name] = _coerce(hints[f.name], data[f.name], sub)
    obj = cls(**kwargs)
    check = getattr(obj, "validate", None)
    if check is not None:
        check(path)
    return obj


def shipped(cls: type, file: str, section: str | None = None, key: str | None = None, **changes: Any):
    """``cls`` built from a shipped conf file's ``section`` (the one place its values are written), with
    ``changes``; errors name ``key`` (default: the section). How code and tests get a section without
    composing a whole configuration, as BenchMARL's ``get_from_yaml``; the section's values must not
    interpolate other sections."""
    node = OmegaConf.load(CONF_DIR / file)
    data = to_container(node[section] if section else node)
    data.pop("defaults", None)
    return build(cls, {**data, **changes}, key if key is not None else section or "")


def _coerce(hint: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        hint = next(a for a in args if a is not type(None))
        return _coerce(hint, value, path)
    if dataclasses.is_dataclass(hint):
        return build(hint, value, path)
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}={value!r}: expected a mapping")
        return {k: _coerce(args[1], v, f"{path}.{k}") for k, v in value.items()}
    if origin in (list, tuple):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}={value!r}: expected a list")
        return [_coerce(args[0], v, f"{path}[{i}]") for i, v in enumerate(value)] if args else list(value)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}={value!r}: expected a number")
        if not math.isfinite(value):
            raise ConfigError(f"{path}={value!r}: expected a finite number")
        return float(value)
    if hint is int:
        # a whole float is its integer (``3.0`` from a sweep's arithmetic or a YAML file); job identities
        # rely on it (hicms.experiment.identity._canonical)
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}={value!r}: expected an integer")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}={value!r}: expected true or false")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}={value!r}: expected a string")
        return value
    return value
