"""Input files and plan values (issue 18): a bad TLE or stations file, a non-finite plan value, a setting
outside its physical range each fail with a ConfigError naming the key, the file and line (or the value and
the range allowed), never with a NaN in the plan or a bare traceback."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import torch
from conftest import FEW_SLOTS, plan_error

from hicms.config import DATA_DIR, ConfigError, compose, env_setup, plan_config
from hicms.env import make_env
from hicms.network import contact_plan
from hicms.network.contact_plan import build_contact_plan
from hicms.physics.links import LinkBudget
from hicms.physics.orbits import TleSet, read_tle_file, tle_checksum

GPS = DATA_DIR / "tle" / "gps.tle"
GPS_LINES = GPS.read_text().splitlines()  # 3-line format: name, line 1, line 2 of each satellite
TLE_KEY = "scenario.domains.D4.constellation.tle_file"


def with_checksum(line: str) -> str:
    """A TLE line with its checksum digit recomputed (so that only the fault a case makes is left)."""
    return line[:68] + str(tle_checksum(line))


def gps_file(tmp_path: Path, changes: dict[int, str | None], crlf: bool = False) -> Path:
    """gps.tle with lines replaced (by 1-based line number; None drops the line)."""
    lines = [changes.get(n, line) for n, line in enumerate(GPS_LINES, start=1)]
    path = tmp_path / "bad.tle"
    path.write_bytes(("\r\n" if crlf else "\n").join(ln for ln in lines if ln is not None).encode() + b"\n")
    return path


L1, L2 = GPS_LINES[1], GPS_LINES[2]  # lines 2 and 3 of the file: the first satellite's elements
L1B = GPS_LINES[4]  # line 5: the second satellite's line 1

# (case, {line number: new text}, the line the message names, what it says is wrong)
BAD_TLES = [
    (
        "bad_checksum",
        {2: L1[:68] + str((int(L1[68]) + 1) % 10)},
        2,
        "TLE line 1 fails its checksum: column 69 reads '2', but columns 1-68 give 1",
    ),
    ("truncated_line", {3: L2[:40]}, 3, "TLE line 2 has 40 columns, a TLE line has 69 (truncated?)"),
    (
        "letters_in_the_epoch",
        {5: L1B[:20] + "ABC" + L1B[23:]},
        5,
        "TLE line 1 columns 21-32 (epoch day of the year) read 'ABC.23522287': not a valid epoch day",
    ),
    (
        "wrong_line_number",
        {3: "3" + L2[1:]},
        3,
        "TLE line 2 starts with '3': line 2 of a TLE starts with '2'",
    ),
    (
        "line_1_numbered_2",
        {2: "2" + L1[1:]},
        2,
        "TLE line 1 starts with '2': line 1 of a TLE starts with '1'",
    ),
    (
        "mismatched_catalogue_numbers",
        {3: with_checksum(L2[:2] + "38834" + L2[7:])},
        3,
        "TLE line 2 carries catalogue number '38834', its line 1 (line 2) '38833'",
    ),
    (
        "eccentricity_of_one",
        {3: with_checksum(L2[:26] + "1.00000" + L2[33:])},
        3,
        "columns 27-33 (eccentricity) read '1.00000': not a valid eccentricity (7 digits after an assumed "
        "decimal point: 0175002 is 0.0175002, so it lies in [0, 1))",
    ),
    (
        "inclination_out_of_range",
        {3: with_checksum(L2[:8] + "190.0000" + L2[16:])},
        3,
        "columns 9-16 (inclination in deg) read 190.0: must lie in [0, 180]",
    ),
    (
        "mean_motion_beyond_the_surface",
        {3: with_checksum(L2[:52] + "18.00564848" + L2[63:])},
        3,
        "columns 53-63 (mean motion in rev/day) read 18.00564848: must lie in (0, 17)",
    ),
    (
        "nan_in_a_field",
        {3: with_checksum(L2[:8] + "     nan" + L2[16:])},
        3,
        "columns 9-16 (inclination in deg) read '     nan': not a valid inclination in deg",
    ),
    (
        "shifted_field",
        {2: with_checksum(L1[:17] + "2" + L1[18:])},
        2,
        "TLE line 1 column 18 reads '2': it separates two fields and must be blank",
    ),
    (
        "perigee_inside_the_earth",
        {3: with_checksum(L2[:26] + "9999999" + L2[33:])},
        2,
        "sgp4 rejects this TLE at its own epoch: sgp4 error 3, perturbed eccentricity is outside the range",
    ),
    ("ends_before_line_2", {n: None for n in range(72, 73)}, 71, "the file ends before line 2 of this TLE"),
    (
        "name_line_in_place_of_line_1",
        {2: "GPS BIIF-3 AGAIN"},
        2,
        "TLE line 1 starts with 'G': line 1 of a TLE starts with '1'",
    ),
    (
        "a_satellite_twice",
        {4: GPS_LINES[0], 5: L1, 6: L2},
        5,
        "catalogue number '38833' appears twice (first at line 2)",
    ),
]


@pytest.mark.parametrize(
    ("changes", "line", "fault"), [c[1:] for c in BAD_TLES], ids=[c[0] for c in BAD_TLES]
)
def test_a_bad_tle_names_the_file_the_line_and_the_fault(tmp_path, changes, line, fault):
    path = gps_file(tmp_path, changes)
    with pytest.raises(ConfigError) as info:
        read_tle_file(path)
    assert str(info.value).startswith(f"{path}:{line}: "), str(info.value)
    assert fault in str(info.value)


@pytest.mark.parametrize("case", ["letters_in_the_epoch", "truncated_line"])
def test_a_bad_tle_fails_the_plan_naming_the_key_and_the_file(tmp_path, case):
    """Regression (issue 18): letters in the epoch gave NaN positions in every slot of the plan, and a
    truncated line a perigee altitude of -6378 km, neither naming the file."""
    _, changes, line, fault = next(c for c in BAD_TLES if c[0] == case)
    path = gps_file(tmp_path, changes)
    message = plan_error(["scenario=k4_gps_tle", "scenario.name=gps_bad", f"{TLE_KEY}={path}"])
    assert message.startswith(f"{TLE_KEY}={str(path)!r}: {path}:{line}: ")
    assert fault in message


def test_the_shipped_gps_sample_loads():
    tles = read_tle_file(GPS)
    assert len(tles) == 24 and tles[0][0] == "GPS BIIF-3  (PRN 24)"


def test_crlf_and_two_line_files_load(tmp_path):
    crlf = read_tle_file(gps_file(tmp_path, {}, crlf=True))
    assert crlf == read_tle_file(GPS)
    # a 2-line file: no name lines, so each satellite is named by its catalogue number
    two_line = gps_file(tmp_path, {n: None for n in range(1, len(GPS_LINES) + 1, 3)})
    tles = read_tle_file(two_line)
    assert [name for name, _, _ in tles][:2] == ["38833", "32711"]
    assert [lines for _, *lines in tles] == [lines for _, *lines in crlf]


def test_an_empty_tle_file_is_named(tmp_path):
    path = tmp_path / "empty.tle"
    path.write_text("# no satellites\n\n")
    with pytest.raises(ConfigError, match=f"^{re.escape(str(path))}: holds no TLE$"):
        read_tle_file(path)


def test_an_epoch_far_from_the_tles_names_epoch_file_satellite_and_sgp4_error():
    # past the age limit every satellite is left out and the plan refused (tests/test_bad_input.py); without
    # the limit, the satellites sgp4 cannot carry are left out, and the plan that cannot be built without them
    # names them
    no_limit = "scenario.domains.D4.constellation.max_age_days=1e9"
    message = plan_error(["scenario=k4_gps_tle", "scenario.epoch_utc=1990-01-01T00:00:00Z", no_limit])
    assert message.startswith(
        f"{TLE_KEY}='tle/gps.tle' at epoch 1990-01-01T00:00:00Z: planes=6, but only 4 satellites are on the shell"
    )
    assert (
        "satellites were left out, first 'GPS BIIF-3  (PRN 24)': sgp4 cannot carry it to the epoch: sgp4 error 1, "
        "mean eccentricity is outside the range 0.0 to 1.0" in message
    )


# ------------------------------------------------------------------------------------------- stations files
HEADER = "name,latitude_deg,longitude_deg,altitude_m,source"
KIRUNA = "Kiruna,67.8571278,20.9643250,402.2,ESA"
BAD_STATIONS = [
    ("header_only", [HEADER], 1, "a header and no station: a ground network needs at least one"),
    ("empty_file", [], 1, "an empty file: a stations file starts with a header line"),
    (
        "missing_column",
        ["name,latitude_deg,longitude_deg", "Kiruna,67.857,20.964"],
        1,
        "the header lacks column 'altitude_m' (the columns are name, latitude_deg, longitude_deg, altitude_m "
        "and optionally source)",
    ),
    (
        "unknown_column",
        ["name,latitude_deg,longitude_deg,altitude_km", "Kiruna,67.857,20.964,0.4"],
        1,
        "the header lacks column 'altitude_m'",
    ),
    (
        "extra_column",
        [HEADER + ",owner", KIRUNA + ",ESA"],
        1,
        "the header names an unknown column 'owner'",
    ),
    (
        "altitude_in_km_below_the_earth",
        [HEADER, KIRUNA, "Deep,10.0,10.0,-9000000,x"],
        3,
        "station 'Deep': altitude_m=-9000000.0: must lie in [-500, 9000] (metres above the WGS84 ellipsoid",
    ),
    (
        "latitude_beyond_the_pole",
        [HEADER, "Pole,-91.5,0.0,0.0,x"],
        2,
        "station 'Pole': latitude_deg=-91.5: must lie in [-90, 90]",
    ),
    (
        "not_a_number",
        [HEADER, "Kiruna,north,20.96,402.2,x"],
        2,
        "station 'Kiruna': latitude_deg='north': not a number",
    ),
    (
        "nan_altitude",
        [HEADER, "Kiruna,67.86,20.96,nan,x"],
        2,
        "station 'Kiruna': altitude_m=nan: expected a finite number",
    ),
    ("short_row", [HEADER, "Kiruna,67.86,20.96"], 2, "row 1 has 3 fields, the header 5"),
    ("long_row", [HEADER, KIRUNA + ",spare"], 2, "row 1 has 6 fields, the header 5"),
    ("no_name", [HEADER, ",67.86,20.96,402.2,x"], 2, "station '': name='': a station needs a name"),
    (
        "duplicate_name",
        [HEADER, KIRUNA, "Redu,50.0,5.1,386.6,x", KIRUNA],
        4,
        "station name 'Kiruna' appears twice (first at line 2)",
    ),
]


@pytest.mark.parametrize(
    ("lines", "line", "fault"), [c[1:] for c in BAD_STATIONS], ids=[c[0] for c in BAD_STATIONS]
)
def test_a_bad_stations_file_names_the_file_the_line_and_the_fault(tmp_path, lines, line, fault):
    path = tmp_path / "stations.csv"
    path.write_text("".join(f"{ln}\n" for ln in lines))
    message = plan_error([f"ground.stations_file={path}"])
    assert message.startswith(f"ground.stations_file={str(path)!r}: {path}:{line}: "), message
    assert fault in message


def test_a_stations_file_with_crlf_and_spaces_after_commas_loads(tmp_path):
    path = tmp_path / "stations.csv"
    path.write_bytes(
        b"name, latitude_deg, longitude_deg, altitude_m\r\nKiruna, 67.8571278, 20.964325, 402.2\r\n"
    )
    plan = build_contact_plan(
        plan_config(compose(["scenario=k2", f"ground.stations_file={path}", *FEW_SLOTS]))
    )
    assert [s.name for s in plan.stations] == ["Kiruna"] and plan.stations[0].altitude_m == 402.2


def test_inline_stations_with_one_name_twice_are_refused():
    station = "name:A,latitude_deg:{0},longitude_deg:{0},altitude_m:0.0,source:x"
    stations = f"[{{{station.format(0.0)}}},{{{station.format(1.0)}}}]"
    with pytest.raises(
        ConfigError, match=re.escape("ground.stations[1].name='A': station names must be unique")
    ):
        plan_config(compose(["ground.stations_file=null", f"ground.stations={stations}"]))


def test_an_inline_station_gives_every_key():
    """An inline station's altitude is physics (it is no default 0): one left out is named."""
    stations = "[{name:A,latitude_deg:0.0,longitude_deg:0.0,source:x}]"
    with pytest.raises(ConfigError, match=re.escape("ground.stations[0].altitude_m: missing required key")):
        plan_config(compose(["ground.stations_file=null", f"ground.stations={stations}"]))


# ------------------------------------------------------------------------------------ finite plan values
def nan_at(values: torch.Tensor, index: tuple[int, ...]) -> torch.Tensor:
    out = values.clone()
    out[index] = torch.nan
    return out


@pytest.mark.parametrize(
    ("sample", "place"),
    [(10, "slot 1 of"), (3, "sub-step 3 of slot 0 of")],
)
def test_a_non_finite_walker_position_names_domain_satellite_and_slot(monkeypatch, sample, place):
    propagate = contact_plan.propagate_elements

    def broken(elements, times_s, j2=False, device="cpu"):
        pos = propagate(elements, times_s, j2=j2, device=device)
        return nan_at(pos, (sample, 4, 1)) if pos.shape[1] == 48 else pos  # k2's D2 has 48 satellites

    monkeypatch.setattr(contact_plan, "propagate_elements", broken)
    message = plan_error(["scenario=k2"])
    assert message == (
        f"contact plan: a satellite position in km is nan at {place} scenario.domains.D2 satellite 4 "
        "(plane 0, slot 4) (1 of 3024 values are not finite); "
        "its orbit comes from scenario.domains.D2.constellation"
    )


def test_a_non_finite_tle_position_names_the_satellite_and_the_file(monkeypatch):
    positions = TleSet.positions_teme_km
    monkeypatch.setattr(
        TleSet, "positions_teme_km", lambda self, *a: positions(self, *a) * [1.0, 1.0, float("inf")]
    )
    message = plan_error(["scenario=k4_gps_tle"])
    assert message.startswith(
        "contact plan: a satellite position in km is inf at slot 0 of scenario.domains.D4 satellite 0 "
        "(plane 0, slot 0, 'GPS BIIR-8  (PRN 16)') ("
    )
    assert message.endswith(f"its orbit comes from {TLE_KEY}='tle/gps.tle'")


@pytest.mark.parametrize(
    ("target", "index", "fragment"),
    [
        (
            "sunlit_seconds",
            (1, 70),
            "the sunlit time in s is nan at slot 1 of scenario.domains.D2 satellite 4",
        ),
        (
            "elevation_deg",
            (0, 5, 2),
            "the elevation in deg is nan at slot 0 of scenario.domains.D1 satellite 5",
        ),
    ],
)
def test_non_finite_sunlight_and_visibility_are_named(monkeypatch, target, index, fragment):
    real = getattr(contact_plan, target)

    def broken(*args):
        out = real(*args)
        return (nan_at(out[0], index), out[1]) if isinstance(out, tuple) else nan_at(out, index)

    monkeypatch.setattr(contact_plan, target, broken)
    message = plan_error(["scenario=k2"])
    assert message.startswith(f"contact plan: {fragment}"), message
    if target == "elevation_deg":
        assert "seen from station 'Santa Maria'" in message


def test_a_non_finite_link_rate_names_the_link(monkeypatch):
    monkeypatch.setattr(LinkBudget, "rate_mbps", lambda self, r: r * float("nan"))
    message = plan_error(["scenario=k2"])
    assert re.match(
        r"contact plan: the ISL/IDL rate in Mbps is nan at slot 0 on link \d+ between scenario\.domains\.D\d "
        r"satellite \d+ \(plane \d+, slot \d+\) and scenario\.domains\.D\d satellite .*; "
        r"the rate comes from the links settings$",
        message,
    ), message


# ------------------------------------------------------------------------------------------ physical ranges
@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "geometry.elevation_mask_deg=-60",
            "geometry.elevation_mask_deg=-60.0: must lie in [0, 90): below 0 deg the Earth blocks",
        ),
        ("geometry.elevation_mask_deg=90", "geometry.elevation_mask_deg=90.0: must lie in [0, 90)"),
        ("links.tx_power_w=-20", "links.tx_power_w=-20.0: must be > 0"),
        ("sgl.tx_power_w=-20", "sgl.tx_power_w=-20.0: must be > 0"),
        ("sgl.noise_temperature_k=0", "sgl.noise_temperature_k=0.0: must be > 0"),
        ("sgl.frequency_hz=-8.2e9", "sgl.frequency_hz=-8200000000.0: must be > 0"),
        (
            "ground.stations=[{name:Low,latitude_deg:0.0,longitude_deg:0.0,altitude_m:-9000000,source:x}]",
            "ground.stations[0].altitude_m=-9000000.0: must lie in [-500, 9000]",
        ),
    ],
)
def test_plan_settings_outside_their_physical_range(override, message):
    overrides = (
        [override] if not override.startswith("ground.stations=") else ["ground.stations_file=null", override]
    )
    with pytest.raises(ConfigError, match=re.escape(message)):
        plan_config(compose(["scenario=k2", *overrides]))


@pytest.mark.parametrize(
    ("override", "message"),
    [
        (
            "missions.priority.values.CM.arrival_rate=-1",
            "missions.priority.values.CM.arrival_rate=-1.0: must be a finite number >= 0 "
            "(higher is more urgent)",
        ),
        (
            "missions.priority.values.OM.data_volume=inf",
            "missions.priority.values.OM.data_volume=inf: expected a finite number",
        ),
        (
            "+missions.priority.values.XM={}",
            "missions.priority.values=['CM', 'NM', 'OM', 'XM']: needs values for",
        ),
    ],
)
def test_priority_values_outside_their_range(override, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        env_setup(compose([override]))


@pytest.fixture(scope="module")
def k2_plan():
    return build_contact_plan(plan_config(compose(["scenario=k2", *FEW_SLOTS])))


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            ["scenario.domains.D1.missions.volume_gbit=80"],
            "domain D1's missions.volume_gbit=80.0: must be <= 60 Gbit, the storage of domain D1's "
            "non-cross-domain satellites (NCS: resources.ncs_storage_gbit=60, CS: "
            "resources.cs_storage_gbit=120): a larger mission is dropped on arrival",
        ),
        (
            # every D2 satellite of k2 is a CS (n_cs = the smallest domain's size): its CS storage decides
            ["scenario.domains.D2.missions.volume_gbit=150"],
            "domain D2's missions.volume_gbit=150.0: must be <= 120 Gbit, the storage of domain D2's "
            "cross-domain",
        ),
        (
            ["mode=burst", "mode.burst.volume_gbit=61"],
            "mode.burst.volume_gbit=61.0: must be <= 60 Gbit, the storage of domain D1's non-cross-domain",
        ),
    ],
)
def test_a_mission_volume_above_its_satellites_storage_is_refused(k2_plan, overrides, message):
    """Regression (issue 18): such a volume was accepted, and every mission of the domain then dropped."""
    with pytest.raises(ConfigError, match=re.escape(message)):
        make_env(["scenario=k2", *FEW_SLOTS, *overrides], plan=k2_plan)


def test_a_mission_volume_equal_to_the_storage_fits(k2_plan):
    env = make_env(["scenario=k2", *FEW_SLOTS, "scenario.domains.D1.missions.volume_gbit=60"], plan=k2_plan)
    assert env.classes[0].volume_gbit == 60.0
