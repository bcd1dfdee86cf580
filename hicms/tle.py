"""A TLE file as a domain: how hicms organises it into a +Grid, and a domain file that flies it.

    python -m hicms.tle iridium-NEXT.txt --like d1 --write myconf/domain/iridium.yaml

prints the planes, the pattern and every satellite left out (with its reason), at this file's TLE epoch unless
``--epoch`` names another (a scenario of several TLE files starts at the latest of their epochs), and with
``--write`` writes a domain file over conf/domain_base/domain.yaml (which lists every key and the values of
those left out): ``source: tle``, the file, the keys given here (planes, sats per plane, pattern), and the
name, mission type and missions of the stock domain ``--like``. The file is used by swapping it in:
``--config-dir myconf domain@scenario.domains.D1=iridium scenario.name=...`` (docs/own_constellation.md).
"""

from __future__ import annotations

import argparse
import functools
import logging
import sys
from pathlib import Path

from omegaconf import OmegaConf

from hicms.atomic import atomic_open
from hicms.cli import report_errors
from hicms.config import (
    CONF_DIR,
    DATA_DIR,
    ConfigError,
    base_constellation,
    check_epoch,
    resolve_data_path,
)
from hicms.network.constellation import organise_tles
from hicms.network.contact_plan import tle_epoch, warn_stale_tles
from hicms.physics.orbits import TleSet, read_tle_file
from hicms.physics.time import parse_epoch_utc

PROG = "python -m hicms.tle"


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("tle_file", help="a TLE file (3-line or 2-line, as CelesTrak serves it)")
    p.add_argument("--epoch", help="ISO 8601 date-time to organise at (default: the TLEs' epoch)")
    p.add_argument("--planes", type=int, help="the plane count (default: detected)")
    p.add_argument(
        "--sats-per-plane", type=int, help="satellites kept per plane (default: the smallest plane)"
    )
    p.add_argument("--pattern", choices=("delta", "star"), help="default: detected from the planes' RAANs")
    p.add_argument(
        "--like",
        help="stock domain (conf/domain/NAME.yaml) whose name, mission type and missions "
        "the written domain takes (default d1)",
        default="d1",
    )
    p.add_argument("--write", help="write a domain file here (an existing file is replaced)")
    return p


def domain_text(tle_file: str, like: str, constellation: dict) -> str:
    """A domain file flying ``tle_file``: the stock domain ``like``'s name, mission type and missions."""
    stock_path = CONF_DIR / "domain" / f"{like}.yaml"
    if not stock_path.is_file():
        stock = sorted(p.stem for p in (CONF_DIR / "domain").glob("*.yaml"))
        raise ConfigError(f"--like={like!r}: no such stock domain (one of {stock})")
    stock = OmegaConf.to_container(OmegaConf.load(stock_path))
    body = {
        "name": stock["name"],
        "mission_type": stock["mission_type"],
        "resembles": f"TLEs of {Path(tle_file).name}",
        "source_note": f"{tle_file}, organised by hicms.network.constellation (written by {PROG})",
        "constellation": {"source": "tle", "tle_file": tle_file, **constellation},
        "missions": stock["missions"],
    }
    head = f"# {stock['name']} flown from {tle_file} (written by {PROG}; the keys: conf/domain_base/domain.yaml)\n"
    defaults = "defaults:\n  - /domain_base/domain@_here_\n  - _self_\n\n"
    return head + defaults + OmegaConf.to_yaml(OmegaConf.create(body))


@functools.partial(report_errors, prog=PROG)
def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stdout)
    path = resolve_data_path(args.tle_file)
    if not path.is_file():
        raise ConfigError(
            f"{args.tle_file}: no such file (looked for in the working directory and in {DATA_DIR})"
        )
    tles = read_tle_file(path)
    keys = {"planes": args.planes, "sats_per_plane": args.sats_per_plane, "pattern": args.pattern}
    given = {k: v for k, v in keys.items() if v is not None}
    con = base_constellation(source="tle", tle_file=args.tle_file, **given)
    if args.epoch:
        check_epoch("--epoch", args.epoch)
    epoch = parse_epoch_utc(args.epoch) if args.epoch else tle_epoch({"file": tles})
    print(f"{path}: {len(tles)} TLEs, organised at {epoch.isoformat().replace('+00:00', 'Z')}")
    grid = organise_tles(tles, epoch, str(path), con, list_left_out=True)
    warn_stale_tles(TleSet(grid.tles), epoch, str(path), con.stale_days)
    for p, raan in enumerate(grid.plane_raan_deg):
        names = [n for n, _, _ in grid.tles[p * grid.sats_per_plane : (p + 1) * grid.sats_per_plane]]
        print(f"plane {p} (RAAN {raan:.1f} deg): {', '.join(names)}")
    if args.write:
        out = Path(args.write)
        out.parent.mkdir(parents=True, exist_ok=True)
        # the file as the domain will find it: under hicms/data relative to it, anywhere else absolute
        found = path.resolve()
        shown = str(found.relative_to(DATA_DIR)) if found.is_relative_to(DATA_DIR) else str(found)
        with atomic_open(out, "w") as fh:
            fh.write(domain_text(shown, args.like, given))
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
