"""Contact-plan export: the plan's arrays as an npz, and its contacts as an ION contact plan for DTN tools.

``export_plan`` writes ``contact_plan.npz``, ``contact_plan.txt`` and, last, ``manifest.json`` (the two files'
SHA-256 digests and the scenario); ``python -m hicms.export`` is its command line. From Python::

    from hicms.config import compose, plan_config
    from hicms.network.contact_plan import build_contact_plan
    from hicms.network.export import export_plan, read_ion, verified_manifest

    plan = build_contact_plan(plan_config(compose(["scenario=k2"])))
    export_plan(plan, "k2", scenario="k2")
    verified_manifest("k2")  # the manifest, once the files are checked against it
    ion = read_ion("k2/contact_plan.txt")  # per-slot rates of every directed node pair

ION numbering: satellites are nodes 1..N in the npz order, stations N+1..N+G. See docs/contact_plan.md.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from hicms.atomic import atomic_open
from hicms.config import ConfigError
from hicms.network.contact_plan import ContactPlan
from hicms.physics.constants import EARTH_RADIUS_KM, SPEED_OF_LIGHT_KM_S
from hicms.run_config import writable_folder

log = logging.getLogger(__name__)

NPZ_NAME = "contact_plan.npz"
ION_NAME = "contact_plan.txt"
MANIFEST_NAME = "manifest.json"
MANIFEST_FORMAT = "hicms contact plan export"
# the npz holds exactly these keys (docs/contact_plan.md)
NPZ_KEYS = (
    "epoch_utc",
    "slot_s",
    "n_slots",
    "elevation_mask_deg",
    "los_margin_km",
    "earth_radius_km",
    "domain_propagator",
    "sat_domain",
    "sat_plane",
    "sat_slot",
    "sat_is_cs",
    "sat_elements",
    "sat_tle",
    "sat_pos_ecef_km",
    "station_lat_deg",
    "station_lon_deg",
    "station_alt_m",
    "sgl_visible",
    "sunlit_s",
    "link_edges",
    "link_kind",
    "link_feasible",
    "link_rate_mbps",
)
BYTES_PER_S_PER_MBPS = 1.0e6 / 8.0


def epoch_iso(plan: ContactPlan) -> str:
    """Slot 0 start as ISO 8601 UTC with a ``Z`` suffix (``2022-10-15T04:00:00Z``)."""
    return plan.epoch.isoformat().replace("+00:00", "Z")


def plan_arrays(plan: ContactPlan) -> dict[str, np.ndarray]:
    """The npz content of a plan: exactly ``NPZ_KEYS``, as numpy arrays on the CPU."""

    def cpu(t: torch.Tensor, dtype: type) -> np.ndarray:
        return t.detach().cpu().numpy().astype(dtype, copy=False)

    topo = plan.topology
    stations = plan.stations
    arrays = {
        "epoch_utc": np.array(epoch_iso(plan)),
        "slot_s": np.array(plan.slot_s, dtype=np.float64),
        "n_slots": np.array(plan.n_slots, dtype=np.int64),
        "elevation_mask_deg": np.array(plan.elevation_mask_deg, dtype=np.float64),
        "los_margin_km": np.array(plan.los_margin_km, dtype=np.float64),
        "earth_radius_km": np.array(EARTH_RADIUS_KM, dtype=np.float64),
        "domain_propagator": np.array(plan.domain_propagators, dtype=np.str_),
        "sat_domain": cpu(topo.sat_domain, np.int64),
        "sat_plane": cpu(topo.sat_plane, np.int64),
        "sat_slot": cpu(topo.sat_slot, np.int64),
        "sat_is_cs": cpu(topo.sat_is_cs, np.bool_),
        "sat_elements": cpu(plan.sat_elements, np.float64),
        "sat_tle": np.array(plan.sat_tle, dtype=np.str_),
        "sat_pos_ecef_km": cpu(plan.sat_pos_ecef_km, np.float64),
        "station_lat_deg": np.array([s.latitude_deg for s in stations], dtype=np.float64),
        "station_lon_deg": np.array([s.longitude_deg for s in stations], dtype=np.float64),
        "station_alt_m": np.array([s.altitude_m for s in stations], dtype=np.float64),
        "sgl_visible": cpu(plan.sgl_visible, np.bool_),
        "sunlit_s": cpu(plan.sunlit_s, np.float64),
        "link_edges": cpu(topo.edges, np.int64),
        "link_kind": cpu(topo.edge_kind, np.int64),
        "link_feasible": cpu(plan.link_feasible, np.bool_),
        "link_rate_mbps": cpu(plan.link_rate_mbps, np.float32),
    }
    assert tuple(arrays) == NPZ_KEYS
    return arrays


def write_npz(plan: ContactPlan, path: str | Path) -> Path:
    """Write the plan's arrays (``NPZ_KEYS``) to ``path`` atomically; returns the path."""
    path = Path(path)
    with atomic_open(path, "wb") as fh:
        np.savez(fh, **plan_arrays(plan))
    return path


@dataclass(frozen=True)
class Contacts:
    """Merged contacts, one row per directed contact: slots [start_slot, stop_slot) from src to dst."""

    start_slot: np.ndarray  # [C] int
    stop_slot: np.ndarray  # [C] int, exclusive
    src: np.ndarray  # [C] ION node number
    dst: np.ndarray  # [C] ION node number
    rate_bytes_s: np.ndarray  # [C] int
    owlt_s: np.ndarray  # [C] int, whole light seconds (ceil of the largest range over the contact)


def rate_bytes_s(rate_mbps: np.ndarray) -> np.ndarray:
    """Rates in Mbps to the integer bytes/s that ION takes (rounded to the nearest)."""
    return np.rint(np.asarray(rate_mbps, dtype=np.float64) * BYTES_PER_S_PER_MBPS).astype(np.int64)


def _merged_runs(
    feasible: np.ndarray, rate: np.ndarray, range_km: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Maximal runs of consecutive feasible slots with one rate, per column of [T, L] arrays.

    Returns (column, start slot, stop slot exclusive, rate, largest range in the run), by column then time.
    """
    n_slots = feasible.shape[0]
    key = np.where(feasible, rate, -1)
    edge = np.full((1, key.shape[1]), -1, dtype=key.dtype)
    starts = (key >= 0) & (key != np.concatenate((edge, key[:-1])))
    ends = (key >= 0) & (key != np.concatenate((key[1:], edge)))
    # transposed views make nonzero() enumerate column-major: runs of one column in time order
    column, start = np.nonzero(starts.T)
    _, last = np.nonzero(ends.T)
    # reduceat spans each run's start to the next run's start: past the run's end those slots are infeasible,
    # and their range reads 0
    ranges = np.where(feasible, range_km, 0.0).T.ravel()
    if column.size:
        max_range = np.maximum.reduceat(ranges, column * n_slots + start)
    else:
        max_range = np.zeros(0)
    return column, start, last + 1, key[start, column], max_range


def ion_contacts(plan: ContactPlan) -> Contacts:
    """Every ISL/IDL (both directions) and SGL (satellite to station and back) as merged ION contacts."""
    n_sats, n_stations = plan.n_sats, plan.n_stations
    edges = plan.topology.edges.cpu().numpy()
    sgl_range = torch.linalg.vector_norm(plan.sat_pos_ecef_km[:, :, None] - plan.station_ecef_km, dim=-1)
    # columns: the E links, then the N x G satellite-station pairs (satellite-major)
    feasible = np.concatenate(
        (plan.link_feasible.cpu().numpy(), plan.sgl_visible.cpu().numpy().reshape(plan.n_slots, -1)), axis=1
    )
    rate = np.concatenate(
        (
            rate_bytes_s(plan.link_rate_mbps.cpu().numpy()),
            rate_bytes_s(plan.sgl_rate_mbps.cpu().numpy()).reshape(plan.n_slots, -1),
        ),
        axis=1,
    )
    range_km = np.concatenate(
        (plan.link_range_km.cpu().numpy(), sgl_range.cpu().numpy().reshape(plan.n_slots, -1)), axis=1
    )
    node_a = np.concatenate((edges[:, 0] + 1, np.repeat(np.arange(n_sats), n_stations) + 1))
    node_b = np.concatenate((edges[:, 1] + 1, np.tile(np.arange(n_stations), n_sats) + n_sats + 1))

    column, start, stop, rate_run, max_range = _merged_runs(feasible, rate, range_km)
    owlt = np.ceil(max_range / SPEED_OF_LIGHT_KM_S).astype(np.int64)
    # each run once from a to b, then once from b to a
    src = np.concatenate((node_a[column], node_b[column]))
    dst = np.concatenate((node_b[column], node_a[column]))
    start, stop, rate_run, owlt = (np.tile(a, 2) for a in (start, stop, rate_run, owlt))
    order = np.lexsort((dst, src, start))
    return Contacts(
        start_slot=start[order],
        stop_slot=stop[order],
        src=src[order],
        dst=dst[order],
        rate_bytes_s=rate_run[order],
        owlt_s=owlt[order],
    )


def _seconds_text(slots: np.ndarray, slot_s: float) -> list[str]:
    """Slot boundaries as ION relative times: whole seconds if the slot length is whole, else milliseconds."""
    seconds = slots.astype(np.float64) * slot_s
    if float(slot_s).is_integer():
        return [str(s) for s in seconds.astype(np.int64).tolist()]
    return [f"{s:.3f}" for s in seconds.tolist()]


def ion_header(plan: ContactPlan) -> list[str]:
    """Comment lines: what the file is, its units, the node numbering and the metadata ``read_ion`` needs."""
    n_sats, topo = plan.n_sats, plan.topology
    lines = [
        "# hicms contact plan (ION ionadmin commands)",
        f"# epoch (time 0 = start of slot 0): {epoch_iso(plan)}",
        "# a contact +START +STOP FROM TO RATE: START/STOP in seconds after the epoch, RATE in bytes/s",
        "# a range +START +STOP FROM TO OWLT: OWLT in whole light seconds (ceil of the largest range)",
        "# consecutive feasible slots of one link with the same rate are merged into one contact",
        f"# slot_s: {plan.slot_s!r}",
        f"# n_slots: {plan.n_slots}",
        f"# n_satellites: {n_sats}",
        f"# n_stations: {plan.n_stations}",
        f"# nodes 1..{n_sats}: satellites in contact_plan.npz order; "
        f"{n_sats + 1}..{n_sats + plan.n_stations}: stations",
    ]
    first = 1
    for k, (name, domain) in enumerate(zip(plan.domain_names, plan.domains, strict=True)):
        con = domain.constellation
        n_k = int((topo.sat_domain == k).sum())
        lines.append(
            f"# nodes {first}..{first + n_k - 1}: domain {name} ({con.planes} planes x "
            f"{con.sats_per_plane}, node = {first} + plane * {con.sats_per_plane} + slot)"
        )
        first += n_k
    lines += [
        f"# node {n_sats + 1 + g}: station {s.name} ({s.latitude_deg:.4f}, {s.longitude_deg:.4f})"
        for g, s in enumerate(plan.stations)
    ]
    return lines


def write_ion(plan: ContactPlan, path: str | Path) -> Path:
    """Write the plan as an ION contact plan (contacts, then ranges) to ``path`` atomically; returns it."""
    path = Path(path)
    c = ion_contacts(plan)
    start = _seconds_text(c.start_slot, plan.slot_s)
    stop = _seconds_text(c.stop_slot, plan.slot_s)
    src, dst = c.src.tolist(), c.dst.tolist()
    body = [
        f"a contact +{a} +{b} {f} {t} {r}"
        for a, b, f, t, r in zip(start, stop, src, dst, c.rate_bytes_s.tolist(), strict=True)
    ]
    body += [
        f"a range +{a} +{b} {f} {t} {o}"
        for a, b, f, t, o in zip(start, stop, src, dst, c.owlt_s.tolist(), strict=True)
    ]
    with atomic_open(path, "w") as fh:
        fh.write("\n".join(ion_header(plan) + body) + "\n")
    return path


@dataclass
class IonPlan:
    """An ION contact plan read back per slot: each directed node pair's rate (or OWLT) in every slot."""

    slot_s: float
    n_slots: int
    n_sats: int
    n_stations: int
    rate_bytes_s: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)  # [T], -1 = no contact
    owlt_s: dict[tuple[int, int], np.ndarray] = field(default_factory=dict)  # [T], -1 = no range

    def rate(self, src: int, dst: int) -> np.ndarray:
        """Per-slot rate in bytes/s from node ``src`` to ``dst``, -1 where there is no contact."""
        return self.rate_bytes_s.get((src, dst), np.full(self.n_slots, -1, dtype=np.int64))


def read_ion(path: str | Path) -> IonPlan:
    """Parse a plan written by ``write_ion`` back to per-slot rates and OWLTs; errors name the line."""
    path = Path(path)
    meta: dict[str, str] = {}
    commands: list[tuple[int, list[str]]] = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        text = line.strip()
        if not text:
            continue
        if text.startswith("#"):
            key, sep, value = text[1:].partition(":")
            if sep and key.strip() in ("slot_s", "n_slots", "n_satellites", "n_stations"):
                meta[key.strip()] = value.strip()
            continue
        commands.append((number, text.split()))
    missing = [k for k in ("slot_s", "n_slots", "n_satellites", "n_stations") if k not in meta]
    if missing:
        raise ConfigError(f"{path}: header lacks '# {missing[0]}: ...' (not a plan written by hicms.export)")
    plan = IonPlan(
        slot_s=float(meta["slot_s"]),
        n_slots=int(meta["n_slots"]),
        n_sats=int(meta["n_satellites"]),
        n_stations=int(meta["n_stations"]),
    )
    tables = {"contact": plan.rate_bytes_s, "range": plan.owlt_s}
    for number, tokens in commands:
        where = f"{path}:{number}"
        if len(tokens) != 7 or tokens[0] != "a" or tokens[1] not in tables:
            raise ConfigError(f"{where}: expected 'a contact|range +START +STOP FROM TO VALUE', got {tokens}")
        try:
            first, stop = (_slot_of(tok, plan.slot_s) for tok in tokens[2:4])
            src, dst, value = int(tokens[4]), int(tokens[5]), int(tokens[6])
        except ValueError as err:
            raise ConfigError(f"{where}: {err}") from err
        if not 0 <= first < stop <= plan.n_slots:
            raise ConfigError(f"{where}: slots [{first}, {stop}) outside [0, {plan.n_slots})")
        series = tables[tokens[1]].setdefault((src, dst), np.full(plan.n_slots, -1, dtype=np.int64))
        if (series[first:stop] >= 0).any():
            raise ConfigError(f"{where}: overlaps an earlier {tokens[1]} from node {src} to node {dst}")
        series[first:stop] = value
    return plan


def _slot_of(token: str, slot_s: float) -> int:
    """A ``+SECONDS`` relative time to its slot boundary index; it must lie on a boundary."""
    if not token.startswith("+"):
        raise ConfigError(f"time {token!r} is not relative (+SECONDS)")
    slots = float(token[1:]) / slot_s
    index = round(slots)
    if not math.isclose(slots, index, abs_tol=1e-6):
        raise ConfigError(f"time {token!r} is not a multiple of slot_s={slot_s}")
    return index


def sha256_of(path: Path) -> str:
    with path.open("rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def export_plan(plan: ContactPlan, directory: str | Path, scenario: str) -> tuple[Path, Path, Path]:
    """Write ``contact_plan.npz``, ``contact_plan.txt`` and then ``manifest.json`` into ``directory``.

    An earlier manifest is removed before anything is written, and the new one, holding each file's SHA-256
    digest, is written last: an export cut short leaves no manifest, so none vouches for a mismatched pair.
    """
    directory = writable_folder("export.dir", directory)
    manifest = directory / MANIFEST_NAME
    manifest.unlink(missing_ok=True)
    npz, txt = write_npz(plan, directory / NPZ_NAME), write_ion(plan, directory / ION_NAME)
    content = {
        "format": MANIFEST_FORMAT,
        "scenario": scenario,
        "domains": plan.domain_names,
        "epoch_utc": epoch_iso(plan),
        "slot_s": plan.slot_s,
        "n_slots": plan.n_slots,
        "n_satellites": plan.n_sats,
        "n_stations": plan.n_stations,
        "files": {p.name: {"bytes": p.stat().st_size, "sha256": sha256_of(p)} for p in (npz, txt)},
    }
    with atomic_open(manifest, "w") as fh:
        fh.write(json.dumps(content, indent=2) + "\n")
    return npz, txt, manifest


def verified_manifest(directory: str | Path) -> dict:
    """The manifest of a complete export in ``directory``, after checking each file it lists against its
    size and SHA-256 digest; a ConfigError if the manifest is absent (an export cut short or still running)
    or a file is missing or differs (a file replaced after the export)."""
    directory = Path(directory)
    path = directory / MANIFEST_NAME
    if not path.is_file():
        raise ConfigError(f"{path}: no manifest: not a complete export (cut short, or still being written)")
    try:
        manifest = json.loads(path.read_text())
        files = {name: (entry["bytes"], entry["sha256"]) for name, entry in manifest["files"].items()}
        ok = manifest["format"] == MANIFEST_FORMAT and set(files) == {NPZ_NAME, ION_NAME}
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise ConfigError(f"{path}: not a manifest written by hicms.export ({err!r})") from err
    if not ok:
        raise ConfigError(f"{path}: not a manifest written by hicms.export (its format or file list differs)")
    for name, (size, digest) in files.items():
        file = directory / name
        if not file.is_file():
            raise ConfigError(f"{file}: listed in {MANIFEST_NAME} but missing")
        if file.stat().st_size != size or sha256_of(file) != digest:
            raise ConfigError(f"{file}: differs from its SHA-256 digest in {MANIFEST_NAME} (a torn export)")
    return manifest
