"""Contact-plan export: the npz's keys, dtypes and shapes, the ION file read back to the links, the manifest
that ties them into one unit, the CLI."""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hicms.config import ConfigError, compose, plan_config
from hicms.network import export
from hicms.network.contact_plan import build_contact_plan
from hicms.network.export import read_ion, verified_manifest, write_ion, write_npz

C_KM_S = 299792.458
BYTES_PER_MBPS = 125_000.0


def expected_layout(
    n_slots: int, n_sats: int, n_stations: int, n_links: int, n_domains: int
) -> dict[str, tuple[str, tuple]]:
    """Key -> (dtype kind, shape) of the npz, from docs/contact_plan.md."""
    t, n, g, e, k = n_slots, n_sats, n_stations, n_links, n_domains
    return {
        "epoch_utc": ("U", ()),
        "slot_s": ("f", ()),
        "n_slots": ("i", ()),
        "elevation_mask_deg": ("f", ()),
        "los_margin_km": ("f", ()),
        "earth_radius_km": ("f", ()),
        "domain_propagator": ("U", (k,)),
        "sat_domain": ("i", (n,)),
        "sat_plane": ("i", (n,)),
        "sat_slot": ("i", (n,)),
        "sat_is_cs": ("b", (n,)),
        "sat_elements": ("f", (n, 6)),
        "sat_tle": ("U", (n,)),
        "sat_pos_ecef_km": ("f", (t, n, 3)),
        "station_lat_deg": ("f", (g,)),
        "station_lon_deg": ("f", (g,)),
        "station_alt_m": ("f", (g,)),
        "sgl_visible": ("b", (t, n, g)),
        "sunlit_s": ("f", (t, n)),
        "link_edges": ("i", (e, 2)),
        "link_kind": ("i", (e,)),
        "link_feasible": ("b", (t, e)),
        "link_rate_mbps": ("f", (t, e)),
    }


@pytest.fixture(scope="module")
def plan():
    return build_contact_plan(plan_config(compose(["scenario=k3"])))


@pytest.fixture(scope="module")
def files(plan, tmp_path_factory):
    directory = tmp_path_factory.mktemp("k3")
    return export.export_plan(plan, directory, "k3")


def test_npz_holds_exactly_the_documented_keys(plan, files):
    npz_path, _, _ = files
    layout = expected_layout(
        plan.n_slots, plan.n_sats, plan.n_stations, plan.topology.edges.shape[0], plan.n_domains
    )
    with np.load(npz_path) as data:  # no pickles: every entry is a plain array
        assert sorted(data.files) == sorted(layout)
        for key, (kind, shape) in layout.items():
            assert data[key].dtype.kind == kind, key
            assert data[key].shape == shape, key
        assert data["sat_elements"].dtype == np.float64
        assert str(data["epoch_utc"]) == "2022-10-15T04:00:00Z"
        assert float(data["slot_s"]) == 100.0 and int(data["n_slots"]) == 216
        assert data["domain_propagator"].tolist() == ["j2"] * 3 and float(data["earth_radius_km"]) == 6378.137
        assert float(data["elevation_mask_deg"]) == 10.0 and float(data["los_margin_km"]) == 80.0
        np.testing.assert_array_equal(data["sat_pos_ecef_km"], plan.sat_pos_ecef_km.numpy())
        np.testing.assert_array_equal(data["link_feasible"], plan.link_feasible.numpy())
        np.testing.assert_array_equal(data["link_rate_mbps"], plan.link_rate_mbps.numpy())
        np.testing.assert_array_equal(data["sgl_visible"], plan.sgl_visible.numpy())
        np.testing.assert_array_equal(data["link_kind"], plan.topology.edge_kind.numpy())
        assert data["station_lat_deg"][0] == pytest.approx(-31.0482254)  # New Norcia, first in estrack.csv


def test_ion_file_parses_back_to_the_npz_links(files):
    npz_path, txt_path, _ = files
    ion = read_ion(txt_path)
    with np.load(npz_path) as data:
        feasible, rate_mbps = data["link_feasible"], data["link_rate_mbps"]
        edges, visible = data["link_edges"], data["sgl_visible"]
    n_slots, n_sats, n_stations = visible.shape
    assert (ion.n_slots, ion.n_sats, ion.n_stations, ion.slot_s) == (n_slots, n_sats, n_stations, 100.0)
    rate = np.where(feasible, np.rint(rate_mbps.astype(np.float64) * BYTES_PER_MBPS), -1).astype(np.int64)
    expected = {}
    for e, (a, b) in enumerate(edges.tolist()):
        expected[(a + 1, b + 1)] = expected[(b + 1, a + 1)] = rate[:, e]
    sgl_bytes = int(round(60.0 * BYTES_PER_MBPS))
    for n in range(n_sats):
        for g in range(n_stations):
            if visible[:, n, g].any():
                series = np.where(visible[:, n, g], sgl_bytes, -1)
                expected[(n + 1, n_sats + 1 + g)] = expected[(n_sats + 1 + g, n + 1)] = series
    expected = {pair: series for pair, series in expected.items() if (series >= 0).any()}
    assert set(ion.rate_bytes_s) == set(expected)
    for pair, series in expected.items():
        np.testing.assert_array_equal(ion.rate(*pair), series, err_msg=str(pair))
        # every contact has its range: one light second covers any range below 299,792 km
        np.testing.assert_array_equal(ion.owlt_s[pair], np.where(series >= 0, 1, -1), err_msg=str(pair))


def contact_lines(path: Path) -> list[tuple[int, int, int, int, int]]:
    out = []
    for line in path.read_text().splitlines():
        if line.startswith("a contact"):
            _, _, start, stop, src, dst, rate = line.split()
            out.append((int(src), int(dst), int(start[1:]), int(stop[1:]), int(rate)))
    return out


def test_ion_contacts_are_maximal_merged_runs(files):
    npz_path, txt_path, _ = files
    contacts = sorted(contact_lines(txt_path))
    for prev, cur in zip(contacts, contacts[1:], strict=False):
        if prev[:2] == cur[:2]:
            assert prev[3] <= cur[2], "contacts of one link overlap"
            assert not (prev[3] == cur[2] and prev[4] == cur[4]), "adjacent contacts with one rate not merged"
    with np.load(npz_path) as data:
        feasible, rate = data["link_feasible"], np.rint(data["link_rate_mbps"].astype(np.float64) * 125_000)
        visible = data["sgl_visible"]
    runs = 0
    for e in range(feasible.shape[1]):
        key = np.where(feasible[:, e], rate[:, e], -1)
        runs += sum(1 for t in range(len(key)) if key[t] >= 0 and (t == 0 or key[t - 1] != key[t]))
    # the SGL rate is fixed (60 Mbps by default): one contact per visibility pass
    flat = visible.reshape(visible.shape[0], -1)
    runs += int(flat[0].sum() + (flat[1:] & ~flat[:-1]).sum())
    assert len(contacts) == 2 * runs  # both directions of every run, nothing more
    # intra-plane neighbours on a circular orbit keep one rate: one contact spans the whole plan
    assert (1, 2, 0, 21600, contacts[0][4]) in contacts


def test_ion_header_documents_the_node_numbering(plan, files):
    text = files[1].read_text()
    assert "# nodes 1..138: satellites in contact_plan.npz order; 139..148: stations" in text
    assert "# nodes 1..66: domain D1 (6 planes x 11, node = 1 + plane * 11 + slot)" in text
    assert "# node 139: station New Norcia" in text
    assert "# node 148: station Malindi" in text
    assert "2022-10-15T04:00:00Z" in text
    assert all(line.startswith(("#", "a contact +", "a range +")) for line in text.splitlines())


def test_fractional_slot_length_round_trips(tmp_path):
    plan = build_contact_plan(plan_config(compose(["scenario=k2", "time.slot_s=37.5", "time.n_slots=12"])))
    ion = read_ion(write_ion(plan, tmp_path / "plan.txt"))
    assert ion.slot_s == 37.5
    assert "+37.500" in (tmp_path / "plan.txt").read_text()
    a, b = plan.topology.edges[0].tolist()
    np.testing.assert_array_equal(ion.rate(a + 1, b + 1) >= 0, plan.link_feasible[:, 0].numpy())


def test_writes_are_atomic(plan, tmp_path, monkeypatch):
    path = write_npz(plan, tmp_path / "plan.npz")
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken)
    with pytest.raises(OSError, match="disk full"):
        write_npz(plan, path)
    assert path.read_bytes() == before  # the old file is untouched
    assert sorted(os.listdir(tmp_path)) == ["plan.npz"]  # and no temporary is left behind


def test_read_ion_names_the_bad_line(tmp_path, files):
    bad = tmp_path / "bad.txt"
    bad.write_text(files[1].read_text() + "a contact +0 +50 1 2 10\n")
    with pytest.raises(ValueError, match=r"bad\.txt:\d+: time '\+50' is not a multiple of slot_s=100.0"):
        read_ion(bad)
    bad.write_text("a contact +0 +100 1 2 10\n")
    with pytest.raises(ValueError, match="header lacks"):
        read_ion(bad)


def test_cli_exports_into_export_dir(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "hicms.export", "scenario=k2", "export.dir=out", "time.n_slots=24"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    out = tmp_path / "out"
    # export.dir is resolved against the starting directory, and nothing else is written anywhere
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert sorted(p.name for p in out.iterdir()) == ["contact_plan.npz", "contact_plan.txt", "manifest.json"]
    assert verified_manifest(out)["scenario"] == "k2"
    with np.load(out / "contact_plan.npz") as data:
        assert data["sat_domain"].shape == (66 + 48,) and int(data["n_slots"]) == 24
    ion = read_ion(out / "contact_plan.txt")
    assert (ion.n_sats, ion.n_stations, ion.n_slots) == (114, 10, 24)
    assert "wrote" in result.stdout


def test_cli_refuses_an_export_dir_that_is_a_file(tmp_path):
    (tmp_path / "taken").write_text("not a folder")
    result = subprocess.run(
        [sys.executable, "-m", "hicms.export", "scenario=k2", "export.dir=taken", "time.n_slots=2"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert f"export.dir='{tmp_path / 'taken'}': is a file, not a folder" in result.stderr
    assert (tmp_path / "taken").read_text() == "not a folder"


@pytest.fixture(scope="module")
def small_plans():
    """Two different small plans (another epoch), so that a torn export mixes files of two runs."""
    base = ["scenario=k2", "time.n_slots=2"]
    return (
        build_contact_plan(plan_config(compose(base))),
        build_contact_plan(plan_config(compose([*base, "time.epoch_utc=2022-10-16T04:00:00Z"]))),
    )


def test_manifest_records_the_digest_of_each_file_and_the_scenario(small_plans, tmp_path):
    npz, txt, manifest = export.export_plan(small_plans[0], tmp_path, "k2")
    content = json.loads(manifest.read_text())
    assert content["scenario"] == "k2" and content["domains"] == ["D1", "D2"]
    assert (content["n_slots"], content["n_satellites"], content["n_stations"]) == (2, 114, 10)
    assert content["epoch_utc"] == "2022-10-15T04:00:00Z"
    for path in (npz, txt):
        entry = content["files"][path.name]
        assert entry["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert entry["bytes"] == path.stat().st_size
    assert verified_manifest(tmp_path) == content
    assert sorted(os.listdir(tmp_path)) == ["contact_plan.npz", "contact_plan.txt", "manifest.json"]


def test_no_manifest_while_an_export_is_in_progress(small_plans, tmp_path, monkeypatch):
    export.export_plan(small_plans[0], tmp_path, "k2")
    seen = []
    write_npz_really = export.write_npz

    def watched(plan, path):
        seen.append((tmp_path / export.MANIFEST_NAME).exists())
        return write_npz_really(plan, path)

    monkeypatch.setattr(export, "write_npz", watched)
    export.export_plan(small_plans[1], tmp_path, "k2")
    assert seen == [False]  # the earlier manifest is gone before the first new file is written
    assert verified_manifest(tmp_path)["epoch_utc"] == "2022-10-16T04:00:00Z"


def test_a_torn_export_leaves_no_manifest_vouching_for_it(small_plans, tmp_path, monkeypatch):
    """Regression (issue 18): a killed export into a folder holding an older one left the new npz beside the
    old ION text with nothing to tell them apart."""
    export.export_plan(small_plans[0], tmp_path, "k2")
    old_txt = (tmp_path / export.ION_NAME).read_bytes()

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(export, "write_ion", killed)
    with pytest.raises(KeyboardInterrupt):
        export.export_plan(small_plans[1], tmp_path, "k2")
    # the new npz sits beside the old ION text, and no manifest vouches for the pair
    assert sorted(os.listdir(tmp_path)) == ["contact_plan.npz", "contact_plan.txt"]
    assert (tmp_path / export.ION_NAME).read_bytes() == old_txt
    with np.load(tmp_path / export.NPZ_NAME) as data:
        assert str(data["epoch_utc"]) == "2022-10-16T04:00:00Z"
    with pytest.raises(ConfigError, match=r"manifest\.json: no manifest: not a complete export"):
        verified_manifest(tmp_path)


def test_verified_manifest_names_a_file_that_differs(small_plans, tmp_path):
    export.export_plan(small_plans[0], tmp_path, "k2")
    write_ion(small_plans[1], tmp_path / export.ION_NAME)  # replaced after the export
    with pytest.raises(
        ConfigError, match=r"contact_plan\.txt: differs from its SHA-256 digest in manifest\.json"
    ):
        verified_manifest(tmp_path)
    (tmp_path / export.ION_NAME).unlink()
    with pytest.raises(ConfigError, match=r"contact_plan\.txt: listed in manifest\.json but missing"):
        verified_manifest(tmp_path)
    (tmp_path / export.MANIFEST_NAME).write_text("{}")
    with pytest.raises(ConfigError, match="not a manifest written by hicms.export"):
        verified_manifest(tmp_path)


@pytest.mark.parametrize("case", ["file", "under_a_file"])
def test_export_dir_is_checked_before_any_work(small_plans, tmp_path, case):
    taken = tmp_path / "taken"
    taken.write_text("x")
    directory = taken if case == "file" else taken / "plans"
    why = "is a file, not a folder" if case == "file" else "cannot write there"
    with pytest.raises(ConfigError, match=f"export.dir='{re.escape(str(directory))}': {why}"):
        export.export_plan(small_plans[0], directory, "k2")
    assert sorted(os.listdir(tmp_path)) == ["taken"]


def test_export_dir_is_created_when_absent(small_plans, tmp_path):
    export.export_plan(small_plans[0], tmp_path / "a" / "b", "k2")
    assert verified_manifest(tmp_path / "a" / "b")["scenario"] == "k2"
