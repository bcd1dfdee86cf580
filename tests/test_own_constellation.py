"""A CelesTrak TLE file as a domain (hicms.network.constellation, python -m hicms.tle): planes, orbital order,
spares and off-shell satellites from the shipped Iridium NEXT sample in catalogue order; the structure checks
every domain passes; the epoch a TLE scenario flies at; what an export records; the config ergonomics; and the
three commands of docs/own_constellation.md."""

from __future__ import annotations

import json
import random
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from sgp4.api import Satrec

from hicms.config import DATA_DIR, ConfigError, ConstellationConfig, base_constellation, compose, plan_config
from hicms.network.constellation import grid_findings, orbit_angles, organise_tles, thin_plane
from hicms.network.contact_plan import build_contact_plan, tle_epoch
from hicms.physics.orbits import WalkerPattern, propagate_elements, read_tle_file
from hicms.physics.time import julian_date

REPO = Path(__file__).resolve().parent.parent
IRIDIUM = DATA_DIR / "tle" / "iridium_next.tle"
# the sample's operational satellites off the shell (in-orbit spares and satellites being lowered), by name
OFF_SHELL = {115, 124, 161, 162, 169, 170, 174, 175, 176, 177, 178, 179, 181}


def tle_domain(**keys) -> ConstellationConfig:
    return base_constellation(source="tle", tle_file="sample.tle", **keys)


def circular_walker(*args, raan_spread_deg: float = 360.0, **keys) -> WalkerPattern:
    """A circular Walker pattern with the first plane at RAAN 0."""
    return WalkerPattern(
        *args,
        **keys,
        raan_spread_deg=raan_spread_deg,
        raan_offset_deg=0.0,
        eccentricity=0.0,
        arg_perigee_deg=0.0,
    )


@pytest.fixture(scope="module")
def iridium():
    tles = read_tle_file(IRIDIUM)
    return tles, tle_epoch({"D1": tles})


def test_the_iridium_sample_in_catalogue_order_makes_six_star_planes_of_eleven(iridium):
    tles, epoch = iridium
    assert len(tles) == 80 and epoch.isoformat() == "2026-11-19T22:41:00+00:00"
    catalogue = [l1[2:7] for _, l1, _ in tles]
    assert catalogue == sorted(catalogue)  # the file is in catalogue order, not orbital order
    grid = organise_tles(tles, epoch, "sample", tle_domain())
    assert (grid.planes, grid.sats_per_plane, grid.pattern) == (6, 11, "star")
    assert {int(o.name.split()[1]) for o in grid.left_out if o.why.startswith("off the shell")} == OFF_SHELL
    spares = [o for o in grid.left_out if o.why.startswith("a spare")]
    assert [o.name for o in spares] == ["IRIDIUM 105"] and "holds 12 satellites, the +Grid 11" in spares[
        0
    ].why
    assert len(grid.tles) == 66 and len(grid.left_out) == 14
    # the same file in any order gives the same +Grid
    shuffled = tles[:]
    random.Random(3).shuffle(shuffled)
    assert organise_tles(shuffled, epoch, "shuffled", tle_domain()).tles == grid.tles


def sgp4_angles(tles, epoch):
    """Inclination, RAAN and argument of latitude [N] (deg) straight from sgp4, an independent reading."""
    jd = julian_date(epoch)
    r, v = [], []
    for _, l1, l2 in tles:
        err, ri, vi = Satrec.twoline2rv(l1, l2).sgp4(int(jd), jd - int(jd))
        assert err == 0
        r.append(ri)
        v.append(vi)
    return orbit_angles(np.array(r), np.array(v))


def test_each_plane_is_one_orbit_in_orbital_order_and_neighbouring_planes_pair_their_slots(iridium):
    tles, epoch = iridium
    grid = organise_tles(tles, epoch, "sample", tle_domain())
    _, raan, u = sgp4_angles(grid.tles, epoch)
    raan, u = raan.reshape(6, 11), u.reshape(6, 11)
    # one RAAN per plane (within 1 deg), planes counting up by about 31.6 deg from the seam
    spread = np.abs((raan - raan[:, :1] + 180) % 360 - 180).max()
    assert spread < 1.0
    steps = (np.diff(raan[:, 0]) + 180) % 360 - 180
    assert np.all((steps > 29) & (steps < 34))
    # within a plane u increases slot by slot and goes round exactly once: 11 gaps of about 360/11 deg
    gaps = (np.roll(u, -1, axis=1) - u) % 360
    assert np.allclose(gaps.sum(axis=1), 360.0) and gaps.min() > 25 and gaps.max() < 41
    # slot s of plane p + 1 is the satellite of that plane nearest in u to slot s of plane p
    lead = (u[1:] - u[:-1] + 180) % 360 - 180
    assert np.abs(lead).max() < 360 / 11 / 2 + 2


def test_a_spare_is_dropped_so_the_kept_satellites_are_the_most_evenly_spread():
    # five in a plane, four kept: the two closest are 100 and 110; of them 110 has the nearer other neighbour
    # (130), so 110 goes and the gaps are 100, 30 (100 -> 130), ...
    u = np.array([0.0, 100.0, 110.0, 130.0, 250.0])
    assert sorted(u[thin_plane(u, 4)].tolist()) == [0.0, 100.0, 130.0, 250.0]
    assert sorted(u[thin_plane(u, 2)].tolist()) == [0.0, 130.0]


def test_the_gps_sample_is_a_delta_and_a_plane_count_that_merges_planes_is_refused():
    tles = read_tle_file(DATA_DIR / "tle" / "gps.tle")
    epoch = tle_epoch({"D4": tles})
    grid = organise_tles(tles, epoch, "gps", tle_domain())
    assert (grid.planes, grid.sats_per_plane, grid.pattern, grid.left_out) == (6, 4, "delta", [])
    with pytest.raises(ConfigError, match=r"^gps: planes=3 puts satellites up to .* not one orbital plane "):
        organise_tles(tles, epoch, "gps", tle_domain(planes=3, sats_per_plane=4))
    with pytest.raises(
        ConfigError, match=r"fewer than sats_per_plane=5 \(plane sizes: \[4, 4, 4, 4, 4, 4\]\)"
    ):
        organise_tles(tles, epoch, "gps", tle_domain(sats_per_plane=5))


def walker_findings(pattern: WalkerPattern, star: bool, order: np.ndarray | None = None):
    pos = propagate_elements(pattern.elements(), torch.tensor([0.0, 1.0]), j2=False)
    if order is not None:
        pos = pos[:, order]
    no_isl = torch.zeros(0, dtype=torch.long)
    return grid_findings(
        "D", pattern.planes, pattern.sats_per_plane, star, pos[0], pos[1], no_isl, torch.zeros(3, 0)
    )


def test_the_structure_checks_name_a_scrambled_plane_and_a_seam_that_contradicts_the_pattern():
    delta = circular_walker(planes=6, sats_per_plane=8, phasing=1, altitude_km=1000.0, inclination_deg=55.0)
    assert walker_findings(delta, star=False) == []
    # satellites of plane 2 in the order 0, 2, 4, 6, 1, 3, 5, 7: twice round the orbit
    order = np.arange(48)
    order[16:24] = 16 + np.array([0, 2, 4, 6, 1, 3, 5, 7])
    (found,) = walker_findings(delta, star=False, order=order)
    assert (
        found.fatal
        and "plane 2's satellites are not in orbital order" in found.problem
        and "2 times" in found.problem
    )
    # planes in the order 0, 2, 1, 3, 4, 5
    planes = np.concatenate([np.arange(8 * p, 8 * p + 8) for p in (0, 2, 1, 3, 4, 5)])
    (found,) = walker_findings(delta, star=False, order=planes)
    assert found.fatal and found.problem.startswith("planes are not in RAAN order")
    # a delta's planes built as a star: the seam joins planes that are as close as any (a warning)
    (found,) = walker_findings(delta, star=True)
    assert (
        not found.fatal
        and "pattern is star, but the seam between the last and the first plane" in found.problem
    )
    star = circular_walker(6, 11, 2, 780.0, 86.4, raan_spread_deg=180.0)
    assert walker_findings(star, star=True) == []
    (found,) = walker_findings(star, star=False)
    assert (
        "pattern is delta, but the seam" in found.problem
        and "spans 210.0 deg against 30.0 deg" in found.problem
    )


def test_a_low_share_of_feasible_isls_is_warned_of():
    delta = circular_walker(planes=3, sats_per_plane=4, phasing=0, altitude_km=1000.0, inclination_deg=55.0)
    pos = propagate_elements(delta.elements(), torch.tensor([0.0, 1.0]), j2=False)
    kinds = torch.tensor([0, 0, 1, 1])
    feasible = torch.tensor([[True, False, False, False], [True, True, False, False]])
    (found,) = grid_findings("D", 3, 4, False, pos[0], pos[1], kinds, feasible)
    assert not found.fatal
    assert found.problem.startswith(
        "only 38% of its ISL-slots are feasible (intra-plane 75%, inter-plane 0%;"
    )


def test_the_shipped_tle_scenario_builds_flies_at_its_tles_epoch_and_exports_its_lines(tmp_path):
    from hicms.network.export import NPZ_NAME, export_plan

    plan = build_contact_plan(plan_config(compose(["scenario=k3_iridium_tle", "time.n_slots=8"])))
    assert plan.epoch.isoformat() == "2026-11-19T22:41:00+00:00"
    d1 = plan.domains[0].constellation
    assert (d1.planes, d1.sats_per_plane, d1.pattern, plan.n_sats) == (6, 11, "star", 66 + 48 + 24)
    intra = plan.topology.edge_kind == 0
    assert bool(plan.link_feasible[:, intra].all())  # every in-plane neighbour pair sees each other
    export_plan(plan, tmp_path, scenario="k3_iridium_tle")
    data = np.load(tmp_path / NPZ_NAME)
    assert data["domain_propagator"].tolist() == ["sgp4", "j2", "j2"]
    lines = data["sat_tle"]
    assert all(lines[:66]) and not any(lines[66:])
    # the recorded lines and the epoch reproduce the exported positions with sgp4 alone
    name, l1, l2 = str(lines[5]).split("\n")
    jd = julian_date(plan.epoch)
    err, r, _ = Satrec.twoline2rv(l1, l2).sgp4(int(jd), jd - int(jd))
    assert err == 0 and np.allclose(r, plan.sat_pos_eci_km[0, 5].numpy(), atol=1e-6)


def test_the_job_identity_holds_the_tle_contents_not_the_path(tmp_path):
    from hicms.experiment import job_identity

    key = "scenario.domains.D1.constellation.tle_file"
    copy = tmp_path / "a.tle"
    copy.write_bytes(IRIDIUM.read_bytes())
    elsewhere = tmp_path / "b" / "a.tle"
    elsewhere.parent.mkdir()
    elsewhere.write_bytes(IRIDIUM.read_bytes())
    named = ["scenario=k3_iridium_tle", "scenario.name=mine"]
    ident = lambda path: job_identity(compose([*named, f"{key}={path}"]))  # noqa: E731
    before = ident(copy)
    assert ident(elsewhere) == before == job_identity(compose(named))
    copy.write_bytes(IRIDIUM.read_bytes().replace(b"IRIDIUM 106", b"IRIDIUM 1O6"))
    assert ident(copy) != before


def test_a_domain_swap_must_name_its_scenario_and_a_config_dir_is_on_the_search_path(tmp_path):
    (tmp_path / "domain").mkdir()
    (tmp_path / "domain" / "mine.yaml").write_text(
        (REPO / "conf" / "domain" / "d1_iridium_tle.yaml").read_text()
    )
    for stock in ([], ["scenario=k3"]):  # naming the stock scenario file does not name the new scenario
        with pytest.raises(
            ConfigError, match=r"^domain@scenario.domains.D1: changes the scenario's satellites"
        ):
            compose([*stock, "domain@scenario.domains.D1=mine"], config_dir=tmp_path)
    cfg = compose(["domain@scenario.domains.D1=mine", "scenario.name=k3_mine"], config_dir=tmp_path)
    assert cfg.scenario.domains.D1.constellation.source == "tle" and cfg.scenario.name == "k3_mine"
    with pytest.raises(ConfigError, match=r"^config_dir='/nonexistent': not a folder$"):
        compose([], config_dir="/nonexistent")


def test_hydra_options_work_in_any_position():
    from hicms.cli import split_hydra_argv

    argv = ["prog", "a=1", "--config-dir", "my", "b=2", "-m", "--config-name=x", "c=3"]
    assert split_hydra_argv(argv) == (["--config-dir", "my", "-m", "--config-name=x"], ["a=1", "b=2", "c=3"])
    # --info takes a topic only when one follows
    assert split_hydra_argv(["prog", "a=1", "--info", "b=2"]) == (["--info"], ["a=1", "b=2"])
    assert split_hydra_argv(["prog", "a=1", "--info", "defaults"]) == (["--info", "defaults"], ["a=1"])


DOC = REPO / "docs" / "own_constellation.md"


def doc_commands() -> list[str]:
    """The three commands of docs/own_constellation.md, in order (```sh blocks, one command each)."""
    return re.findall(r"```sh\n\$ (.+?)\n```", DOC.read_text(), flags=re.S)


def test_the_three_commands_of_the_doc_take_a_celestrak_file_to_an_evaluated_scenario(tmp_path):
    commands = doc_commands()
    assert len(commands) == 3
    (tmp_path / "iridium-NEXT.txt").write_bytes(IRIDIUM.read_bytes())
    outputs = []
    for command in commands:
        args = command.replace("python", sys.executable, 1).split()
        done = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        outputs.append(done.stdout + done.stderr)
    assert (
        "66 of 80 satellites in 6 planes x 11 (star)" in outputs[0]
        and "left out: 13 off the shell, 1 spare" in outputs[0]
    )
    assert (tmp_path / "myconf" / "domain" / "iridium.yaml").is_file()
    assert "k3_iridium: 138 satellites, 10 stations, 337 links, 216 slots of 100 s" in outputs[1]
    # the evaluation line the doc shows
    assert "cgr on k3_iridium (common), 2 episodes: completed 17058.5 +- 2052.1, MCR 0.9950" in outputs[2]
    result = json.loads((tmp_path / "out" / "cgr.json").read_text())
    assert (
        result["scenario"] == "k3_iridium" and result["mean"]["completed"] > 0.9 * result["mean"]["generated"]
    )


def edited(tles, index: int, catalogue: str, line1: dict | None = None, line2: dict | None = None):
    """TLE ``index`` of ``tles`` as another satellite: catalogue number ``catalogue`` (5 characters), fields
    replaced by first column (1-based) and text, checksums recomputed."""
    from hicms.physics.orbits import tle_checksum

    name, l1, l2 = tles[index]
    out = []
    for line, fields in ((l1, line1 or {}), (l2, line2 or {})):
        line = line[:2] + catalogue + line[7:]
        for column, text in fields.items():
            line = line[: column - 1] + text + line[column - 1 + len(text) :]
        out.append(line[:68] + str(tle_checksum(line)))
    return (f"{name} EDIT", *out)


def test_a_satellite_between_planes_and_a_stale_tle_are_left_out_and_the_grid_stands(iridium):
    tles, epoch = iridium
    base = organise_tles(tles, epoch, "sample", tle_domain())
    k = next(i for i, t in enumerate(tles) if t[0].startswith("IRIDIUM 106"))
    raan = float(tles[k][2][17:25])
    between = edited(tles, k, "99990", line2={18: f"{(raan + 15.0) % 360:8.4f}"})
    stale = edited(
        tles, k, "99991", line1={19: "24323.92900000"}
    )  # two years (one of them a leap year) before the others
    grid = organise_tles([*tles, between, stale], epoch, "edited", tle_domain(max_age_days=365))
    assert grid.tles == base.tles
    why = {o.catalogue: o.why for o in grid.left_out}
    assert (
        why["99990"].startswith("between planes: its RAAN cluster at ")
        and "holds 1 satellites" in why["99990"]
    )
    assert why["99991"] == "its TLE is 731 days from the epoch, past max_age_days"


def test_one_plane_is_refused_for_a_file_of_six_and_an_equatorial_walker_checks_clean():
    tles = read_tle_file(DATA_DIR / "tle" / "gps.tle")
    with pytest.raises(
        ConfigError, match=r"^gps: planes=1 puts satellites up to .* \(the RAANs form 6 planes\)"
    ):
        organise_tles(tles, tle_epoch({"D4": tles}), "gps", tle_domain(planes=1))
    ring = circular_walker(planes=1, sats_per_plane=12, phasing=0, altitude_km=35786.0, inclination_deg=0.0)
    assert walker_findings(ring, star=False) == []
    polar = circular_walker(planes=2, sats_per_plane=10, phasing=1, altitude_km=800.0, inclination_deg=90.0)
    assert walker_findings(polar, star=False) == []


def test_the_tle_command_names_a_missing_file_and_a_bad_epoch(tmp_path, capsys):
    from hicms.tle import main

    assert main([str(tmp_path / "none.tle")]) == 2
    assert (
        f"{tmp_path / 'none.tle'}: no such file (looked for in the working directory and in"
        in capsys.readouterr().err
    )
    assert main([str(IRIDIUM), "--epoch", "2026-13-01"]) == 2
    assert "--epoch='2026-13-01': not an ISO 8601 date-time" in capsys.readouterr().err


def test_a_written_domain_file_composes_over_the_domain_base(tmp_path, capsys):
    """``python -m hicms.tle --write`` writes a domain whose unset keys come from conf/domain_base/domain.yaml:
    swapped into a scenario it validates, with the base's shell tolerance and the detected +Grid."""
    from hicms.tle import main

    assert main([str(IRIDIUM), "--like", "d1", "--write", str(tmp_path / "domain" / "iridium.yaml")]) == 0
    cfg = compose(["domain@scenario.domains.D1=iridium", "scenario.name=k3_iridium"], config_dir=tmp_path)
    d1 = {d.name: d for d in plan_config(cfg).scenario.domains.values()}["D1"]
    assert d1.constellation.source == "tle" and d1.constellation.tle_file == "tle/iridium_next.tle"
    assert d1.constellation.shell_tolerance_km == 10.0 and d1.constellation.planes is None
    assert d1.mission_type == "CM"


def test_a_domain_file_without_the_domain_base_is_told_how_to_take_it(tmp_path):
    """A domain file written for an older hicms has no defaults list: the error says which keys it lacks
    and how to take them, not that a TLE domain needs a Walker key."""
    (tmp_path / "domain").mkdir()
    (tmp_path / "domain" / "old.yaml").write_text(
        "name: D1\nmission_type: CM\nresembles: x\nsource_note: y\n"
        "constellation: {source: tle, tle_file: tle/iridium_next.tle}\n"
        "missions: {common_total: 10, volume_gbit: 1.0, survival_slots: 18}\n"
    )
    cfg = compose(["domain@scenario.domains.D1=old", "scenario.name=k3_old"], config_dir=tmp_path)
    with pytest.raises(
        ConfigError,
        match=r"^scenario\.domains\.D1: its domain file leaves out planes, sats_per_plane, altitude_km, .* "
        r"start it with `defaults: \[/domain_base/domain@_here_, _self_\]`$",
    ):
        plan_config(cfg)
