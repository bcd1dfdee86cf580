"""The entry points' error boundary: bad input ends a command with its named message on stderr and a
non-zero exit, never a traceback (``HYDRA_FULL_ERROR=1`` shows the traceback, for Hydra apps and
``python -m hicms.report`` alike).

Hydra prints a ``CompactHydraException`` as its message alone and exits 1; in a multirun every failed job's
message is printed as it fails (the sweep goes on), and Hydra ends the sweep with the first one.
"""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from typing import Any

from hydra.errors import CompactHydraException
from hydra.experimental.callback import Callback

from hicms.errors import HicmsError

DEBUG_ENV = "HYDRA_FULL_ERROR"


class NamedError(CompactHydraException):
    """A hicms error on its way out of a Hydra app."""


def named(err: BaseException) -> HicmsError | None:
    """The named error that ``err`` is, or stands for: an OS error on a file bad input pointed to is named by
    its file; anything else is a bug and keeps its traceback."""
    if isinstance(err, HicmsError):
        return err
    if isinstance(err, OSError) and err.filename is not None:
        return HicmsError(f"{err.filename}: {err.strerror or err}")
    if isinstance(err, MemoryError) or (
        isinstance(err, RuntimeError) and "can't allocate memory" in str(err)
    ):
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        return HicmsError(f"out of memory ({first[:160]}): a smaller scenario, batch or network fits")
    return None


# Hydra's options that take a value, and its flags: argparse takes them only before the overrides
_VALUE_OPTIONS = {
    "-cp",
    "--config-path",
    "-cn",
    "--config-name",
    "-cd",
    "--config-dir",
    "-c",
    "--cfg",
    "-p",
    "--package",
    "--experimental-rerun",
}
_FLAGS = {
    "-m",
    "--multirun",
    "-r",
    "--run",
    "--resolve",
    "-sc",
    "--shell-completion",
    "-h",
    "--help",
    "--hydra-help",
}
# --info takes one of these topics, or none
_INFO = {"-i", "--info"}
_INFO_TOPICS = {"all", "config", "defaults", "defaults-tree", "plugins", "searchpath"}


def split_hydra_argv(argv: list[str]) -> tuple[list[str], list[str]]:
    """Hydra's options (``--config-dir DIR`` and the like, with their values) and the overrides of a command
    line ``argv``, so that the options can go first and work in any position (argparse stops reading options
    at the first override)."""
    options, rest = [], []
    i = 1
    while i < len(argv):
        arg = argv[i]
        name = arg.split("=", 1)[0]
        topic = name in _INFO and i + 1 < len(argv) and argv[i + 1] in _INFO_TOPICS
        if (name in _VALUE_OPTIONS or topic) and "=" not in arg and i + 1 < len(argv):
            options += argv[i : i + 2]
            i += 2
            continue
        if name in _INFO:
            options.append(arg)
            i += 1
            continue
        (options if name in _VALUE_OPTIONS or arg in _FLAGS else rest).append(arg)
        i += 1
    return options, rest


def unparsable_override(overrides: list[str]) -> str | None:
    """The message for the first override outside Hydra's grammar (Hydra's own names only the fragment
    where parsing stopped, not the override), or None."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import OverrideParseException

    parser = OverridesParser.create()
    for override in overrides:
        try:
            parser.parse_overrides([override])
        except OverrideParseException as err:
            lines = [line for line in str(err).splitlines() if line and not line.startswith("See ")]
            return (
                f"override {override!r}: {'; '.join(lines) or 'not in the override grammar'} (Hydra's "
                "override grammar: https://hydra.cc/docs/1.2/advanced/override_grammar/basic)"
            )
    return None


def run_entry_point(main: Callable[[], Any]) -> None:
    """Run a Hydra entry point's ``main`` with Hydra's options accepted in any position; an override outside
    Hydra's grammar ends it with its named message, as Hydra's own errors do (status 1)."""
    options, overrides = split_hydra_argv(sys.argv)
    sys.argv = sys.argv[:1] + options + overrides
    bad = unparsable_override(overrides)
    if bad is not None and not os.environ.get(DEBUG_ENV):
        print(f"error: {bad}", file=sys.stderr)
        sys.exit(1)
    main()


def hydra_task(task: Callable[[Any], Any]) -> Callable[[Any], Any]:
    """Wrap a Hydra task function (below ``@hydra.main``) in the error boundary; a command line that swaps a
    domain must name its scenario (hicms.config.require_scenario_name)."""

    @functools.wraps(task)
    def wrapped(cfg: Any) -> Any:
        try:
            from hydra.core.hydra_config import HydraConfig

            from hicms.config import require_scenario_name

            if HydraConfig.initialized():
                require_scenario_name(list(HydraConfig.get().overrides.task))
            return task(cfg)
        except Exception as err:
            found = named(err)
            if found is None or os.environ.get(DEBUG_ENV):
                raise
            message = f"error: {found}"
            if _in_multirun():
                from hydra.core.hydra_config import HydraConfig

                job = HydraConfig.get().job
                print(
                    f"job {job.num} ({' '.join(job.override_dirname.split(','))}): {message}", file=sys.stderr
                )
            raise NamedError(message) from err

    return wrapped


def _in_multirun() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    return HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN


def report_errors(main: Callable[..., int], prog: str) -> Callable[..., int]:
    """The same boundary for an argparse entry point: a named error prints ``PROG: error: MESSAGE`` and
    returns 2 (argparse's own exit code for bad arguments)."""

    @functools.wraps(main)
    def wrapped(*args: Any, **kwargs: Any) -> int:
        try:
            return main(*args, **kwargs)
        except Exception as err:
            found = named(err)
            if found is None or os.environ.get(DEBUG_ENV):
                raise
            print(f"{prog}: error: {found}", file=sys.stderr)
            return 2

    return wrapped


class OutputFolders(Callback):
    """A Hydra callback (``hydra.callbacks`` in conf/config.yaml): the run or sweep folder Hydra is about to
    make is checked first, so a folder that is a file or cannot be written is named instead of failing in
    Hydra's own code with a traceback. Hydra turns a callback's exceptions into warnings, so the check
    prints its message and exits with status 2 itself."""

    def on_run_start(self, config: Any, **kwargs: Any) -> None:
        self._check("hydra.run.dir", config.hydra.run.dir)

    def on_multirun_start(self, config: Any, **kwargs: Any) -> None:
        self._check("hydra.sweep.dir", config.hydra.sweep.dir)

    @staticmethod
    def _check(key: str, folder: str) -> None:
        from hicms.run_config import writable_folder

        try:
            writable_folder(key, folder)
        except HicmsError as err:
            if os.environ.get(DEBUG_ENV):
                raise
            print(f"error: {err}", file=sys.stderr)
            sys.exit(2)
