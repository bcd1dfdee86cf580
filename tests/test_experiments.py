"""The paper's experiments: every sweep config composes, a tiny version of each runs end to end through the
report, the report's statistics are exact on fixture runs, and failed or missing runs are named, never
averaged."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hydra import compose as hydra_compose
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf
from scipy import stats

from hicms import experiment
from hicms.config import ConfigError, compose, env_setup, hydra_context, plan_config
from hicms.experiment import experiment_config, experiment_names, job_identity, run_point
from hicms.experiment import job as experiment_job
from hicms.missions import mission_classes
from hicms.paper_results import PAPER_ALGORITHMS, PAPER_EXPERIMENTS, SCALABILITY
from hicms.report import main as report_main
from hicms.report import make_report, peak_and_last

EXPERIMENTS = list(PAPER_EXPERIMENTS)
BEYOND_PAPER = ["ablation_k3", "faults"]
REPO = Path(__file__).resolve().parent.parent
# the smallest sweep point that still trains, evaluates and reports: 12 slots, one episode, K = 2
TINY = [
    "time.n_slots=12",
    "train.episodes=1",
    "train.envs=1",
    "eval.episodes=1",
    "++algorithm.minibatch_slots=6",
    "scenario=k2",
    "train.checkpoint_every=1",
]
# one or two points of each sweep, learned and rule-based algorithms
POINTS = {
    "convergence": [["algorithm=hicms", "mode=burst"]],
    "sgl_rate": [["algorithm=idms", "sgl.fixed_rate_mbps=40"], ["algorithm=ncms", "sgl.fixed_rate_mbps=40"]],
    "battery": [["algorithm=ncms", "resources={ncs_battery_kj:50,cs_battery_kj:100}"]],
    "burst_rate": [
        ["algorithm=idms", "mode.burst.rate_per_sat_slot=0.2"],
        ["algorithm=bts", "mode.burst.rate_per_sat_slot=0.2"],
    ],
    "burst_survival": [["algorithm=ncms", "mode.burst.survival_slots=4"]],
    "cm_count": [["algorithm=icms", "scenario.domains.D1.missions.common_total=5280"]],
    "scalability": [["algorithm=ncms", "mode=common"]],
}


def sweep_config(name: str):
    """The experiment composed with its hydra node (hicms.config.compose leaves hydra out)."""
    with hydra_context() as loader:
        cfg = hydra_compose(config_name="config", overrides=[f"+experiment={name}"], return_hydra_config=True)
        parser = OverridesParser.create(config_loader=loader)
        params = [f"{k}={v}" for k, v in cfg.hydra.sweeper.params.items()]
        sweeps = {
            o.get_key_element(): list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.value()]
            for o in parser.parse_overrides(params)
        }
    return cfg, experiment.sweep_jobs(name), sweeps


def test_every_paper_figure_and_table_has_an_experiment():
    assert experiment_names() == sorted(EXPERIMENTS + BEYOND_PAPER)


@pytest.mark.parametrize("name", EXPERIMENTS + BEYOND_PAPER)
def test_experiment_composes_and_its_sweep_parses(name):
    cfg, jobs, sweeps = sweep_config(name)
    assert str(cfg.hydra.mode) == "RunMode.MULTIRUN"
    assert cfg.experiment.name == name
    exp = experiment_config(cfg)
    assert exp.metrics and exp.x
    assert len(sweeps["seed"]) >= 3
    assert len(jobs) == math.prod(len(v) for v in sweeps.values())
    for algorithms in (exp.plots or {}).values():
        assert set(algorithms) <= set(sweeps["algorithm"])
    # every swept value composes into a valid problem (burst rates within the missions they replace, too)
    for key, values in sweeps.items():
        if key == "seed":
            continue
        for value in values:
            point = compose([f"+experiment={name}", f"{key}={value}"])
            experiment_config(point)
            setup, plan = env_setup(point), plan_config(point)
            mission_classes(
                list(plan.scenario.domains.values()), plan.time.n_slots, setup.missions, setup.mode.burst
            )


def test_sweep_values_cover_the_paper_defaults():
    assert "60" in sweep_config("sgl_rate")[2]["sgl.fixed_rate_mbps"]
    assert "{ncs_battery_kj:100,cs_battery_kj:200}" in sweep_config("battery")[2]["resources"]
    assert "3" in sweep_config("burst_survival")[2]["mode.burst.survival_slots"]
    assert "10560" in sweep_config("cm_count")[2]["scenario.domains.D1.missions.common_total"]
    scal = sweep_config("scalability")[2]
    assert scal["scenario"] == ["k2", "k3", "k4", "k5", "k6"] and scal["mode"] == ["common", "burst"]
    assert set(PAPER_ALGORITHMS) <= set(scal["algorithm"])


def test_a_budget_is_reduced_by_override():
    cfg = compose(["+experiment=sgl_rate", "train.episodes=8", "eval.episodes=2"])
    assert (cfg.train.episodes, cfg.eval.episodes) == (8, 2)


def test_bad_experiment_section_names_the_key(tmp_path):
    with pytest.raises(
        ConfigError,
        match=r"experiment\.name=None: not a sweep: choose an experiment with "
        r"\+experiment=NAME",
    ):
        experiment_config(compose())
    with pytest.raises(ConfigError, match=r"experiment\.metrics='per_domain\.D9\.completed'"):
        experiment_config(compose(["+experiment=cm_count", "experiment.metrics=[per_domain.D9.completed]"]))
    with pytest.raises(ConfigError, match=r"experiment\.metrics='completd': unknown metric"):
        experiment_config(compose(["+experiment=sgl_rate", "experiment.metrics=[completd]"]))
    with pytest.raises(ConfigError, match=r"experiment\.x='sgl.rate': no such config key"):
        experiment_config(compose(["+experiment=sgl_rate", "experiment.x=sgl.rate"]))
    with pytest.raises(ConfigError, match=r"experiment\.eval_seed_stride=2: seeds would share mission draws"):
        experiment_config(
            compose(["+experiment=sgl_rate", "experiment.eval_seed_stride=2", "eval.episodes=3"])
        )


def test_a_failing_job_leaves_a_failed_result_and_reraises(tmp_path):
    cfg = compose(["+experiment=sgl_rate", "algorithm=ncms", "experiment.metrics=[completd]", *TINY])
    with pytest.raises(ConfigError, match="completd"):
        run_point(cfg, tmp_path, ["algorithm=ncms"])
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["status"] == "failed" and "experiment.metrics='completd'" in result["error"]
    assert result["experiment"] == "sgl_rate" and result["overrides"] == ["algorithm=ncms"]


def test_a_resumed_job_that_finished_is_not_run_again(tmp_path, monkeypatch):
    """``train.resume=true`` keeps a finished job's result (same overrides, status ok); any other job runs."""
    overrides = ["+experiment=sgl_rate", "algorithm=ncms", "seed=0", *TINY]
    first = run_point(compose(overrides + ["train.resume=true"]), tmp_path, overrides + ["train.resume=true"])
    assert first["status"] == "ok"

    def no_evaluation(*args, **kwargs):
        raise RuntimeError("evaluated again")

    monkeypatch.setattr(experiment_job, "evaluate", no_evaluation)
    again = run_point(compose(overrides + ["train.resume=true"]), tmp_path, overrides + ["train.resume=true"])
    assert again == first
    with pytest.raises(RuntimeError, match="evaluated again"):  # other overrides: not the finished job
        run_point(
            compose(overrides + ["train.resume=true", "eval.episodes=2"]),
            tmp_path,
            overrides + ["train.resume=true", "eval.episodes=2"],
        )
    assert json.loads((tmp_path / "result.json").read_text())["status"] == "failed"
    with pytest.raises(RuntimeError, match="evaluated again"):  # a failed job is no finished one
        run_point(compose(overrides + ["train.resume=true"]), tmp_path, overrides + ["train.resume=true"])


def test_every_algorithm_has_an_identity_at_its_default_budget():
    """Rule-based algorithms have no ``algorithm.episodes`` for ``train.episodes`` to resolve: the identity
    must not need it. Each algorithm, seed and experiment label set is told apart, resuming is not."""
    names = ["hicms", "idms", "icms", "ncms", "bts", "cgr"]
    ids = {name: job_identity(compose(["+experiment=scalability", f"algorithm={name}"])) for name in names}
    assert len(set(ids.values())) == len(names)
    assert job_identity(compose(["+experiment=scalability", "algorithm=cgr", "seed=1"])) != ids["cgr"]
    assert job_identity(compose(["+experiment=sgl_rate", "algorithm=cgr", "train.resume=true"])) == ids["cgr"]
    # the evaluation seed stride counts through the effective evaluation seed, a stride of 0 included
    strides = {
        job_identity(
            compose(
                [
                    "+experiment=scalability",
                    "algorithm=cgr",
                    "seed=1",
                    f"experiment.eval_seed_stride={stride}",
                ]
            )
        )
        for stride in (0, 100, 200)
    }
    assert len(strides) == 3


def test_the_default_point_of_different_sweeps_is_one_job():
    """60 Mbps on the SGL-rate axis, 100 / 200 kJ on the E_max axis, 10560 CMs and the K = 3 Mode 1
    scalability point are the default configuration, written as integers or floats: one identity; so are
    3-slot burst survival and K = 3 Mode 2. 61 Mbps is another."""
    points = [
        ["+experiment=sgl_rate", "sgl.fixed_rate_mbps=60"],
        ["+experiment=battery", "resources.ncs_battery_kj=100", "resources.cs_battery_kj=200"],
        ["+experiment=cm_count", "scenario.domains.D1.missions.common_total=10560"],
        ["+experiment=scalability", "scenario=k3", "mode=common"],
    ]
    ids = {job_identity(compose(point + ["algorithm=hicms"])) for point in points}
    assert len(ids) == 1
    burst = [
        ["+experiment=burst_survival", "mode.burst.survival_slots=3"],
        ["+experiment=burst_survival", "mode.burst.survival_slots=3.0"],
        ["+experiment=scalability", "scenario=k3", "mode=burst"],
    ]
    assert len({job_identity(compose(point + ["algorithm=hicms"])) for point in burst} | ids) == 2
    assert (
        job_identity(compose(["+experiment=sgl_rate", "sgl.fixed_rate_mbps=61", "algorithm=hicms"]))
        not in ids
    )
    assert (
        job_identity(compose(["+experiment=sgl_rate", "sgl.fixed_rate_mbps=60.5", "algorithm=hicms"]))
        not in ids
    )


def _cm_totals(overrides: list[str]) -> list[tuple[bool, int]]:
    """(burst, exact total) of D1's mission classes in the default K = 3 scenario (66 CM satellites, 216 slots)."""
    cfg = compose(overrides)
    setup, plan = env_setup(cfg), plan_config(cfg)
    classes = mission_classes(
        list(plan.scenario.domains.values()), plan.time.n_slots, setup.missions, setup.mode.burst
    )
    return [(c.burst, c.total) for c in classes if c.domain == 0]


def test_burst_cms_replace_common_ones_unless_the_rate_comes_on_top():
    """Mode 2 keeps Mode 1's 10560 CMs: 30 % as bursts, or an explicit rate's 0.05 x 66 x 216 = 712.8 taken
    out of them; the burst-rate sweep adds the rate's bursts to the 7392 common CMs that the share leaves."""
    assert _cm_totals(["mode=burst"]) == [(False, 7392), (True, 3168)]
    assert _cm_totals(["mode=burst", "mode.burst.rate_per_sat_slot=0.05"]) == [(False, 9847), (True, 713)]
    on_top = ["mode=burst", "mode.burst.rate_per_sat_slot=0.05", "mode.burst.rate_on_top=true"]
    assert _cm_totals(on_top) == [(False, 7392), (True, 713)]
    assert _cm_totals(["+experiment=burst_rate", "mode.burst.rate_per_sat_slot=0.05"]) == [
        (False, 7392),
        (True, 713),
    ]
    # without a rate the share's bursts are the rate's: on top of what the share leaves is Mode 2 itself
    assert _cm_totals(["mode=burst", "mode.burst.rate_on_top=true"]) == [(False, 7392), (True, 3168)]


def test_a_key_added_at_its_old_behaviour_keeps_archived_identities():
    """Jobs archived before ``mode.burst.rate_on_top`` existed saved configs without it: at false it is left
    out of the identity, so they are still found; at true it is another job."""
    cfg = compose(["+experiment=burst_survival", "algorithm=hicms"])
    older = OmegaConf.create(OmegaConf.to_container(cfg, resolve=False))
    del older.mode.burst["rate_on_top"]
    assert job_identity(cfg) == job_identity(older)
    rate = ["mode=burst", "mode.burst.rate_per_sat_slot=0.05", "algorithm=hicms"]
    assert job_identity(compose(rate)) != job_identity(compose(rate + ["mode.burst.rate_on_top=true"]))


@pytest.mark.parametrize(
    "scenario",
    [["scenario=k3"], ["scenario=k3", "domain@scenario.domains.D1=d1_iridium_tle", "scenario.name=x"]],
)
def test_the_keys_a_domain_file_leaves_out_keep_archived_identities(scenario):
    """Configs saved before conf/domain_base/domain.yaml wrote out a domain's optional keys lack those the
    domain files then left to the code (``LEFT_TO_THE_CODE``, by the domain's source), the scenario's epoch
    and the ground's empty inline stations: at those values the keys are no part of the identity, in a job's
    and in a checkpoint's; set otherwise they are another job."""
    from hicms.checkpoint import comparable, run_identity
    from hicms.version import LEFT_TO_THE_CODE

    cfg = compose([*scenario, "algorithm=hicms"])
    older = OmegaConf.create(OmegaConf.to_container(cfg, resolve=False))
    for domain in older.scenario.domains.values():
        for key in LEFT_TO_THE_CODE[domain.constellation.source]:
            del domain.constellation[key]
    del older.scenario["epoch_utc"], older.ground["stations"]
    assert job_identity(cfg) == job_identity(older)
    assert comparable(run_identity(cfg)) == comparable(run_identity(older))
    for changed in (
        "scenario.domains.D2.constellation.eccentricity=0.001",
        "scenario.domains.D3.resembles=x",
    ):
        assert job_identity(compose([*scenario, "algorithm=hicms", changed])) != job_identity(cfg)


@pytest.mark.parametrize("algorithm", ["hicms", "icms", "idms", "ncms"])
def test_the_reward_and_learner_options_at_their_old_behaviour_keep_archived_identities(algorithm):
    """Configs saved before env.relay_credit, env.tms_aux_when and the learner's advantage options existed
    lack them: at the old behaviour (unconditional, always, TD(0)) the keys are left out of the identity; any
    other value, the defaults among them, is another job, except the TMS reading for the structures without a
    TMS."""
    legacy = ["env.relay_credit=unconditional", "env.tms_aux_when=always"]
    cfg = compose(["+experiment=scalability", f"algorithm={algorithm}", *legacy])
    older = OmegaConf.create(OmegaConf.to_container(cfg, resolve=False))
    for key in ("relay_credit", "tms_aux_when"):
        del older.env[key]
    for key in ("advantage", "gae_lambda", "normalize_advantage"):
        older.algorithm.pop(key, None)
    assert job_identity(cfg) == job_identity(older)
    others = ["env.relay_credit=store_forward", "env.relay_credit=same_slot", "env.relay_credit=none"]
    tms = ["env.tms_aux_when=no_station"]
    if algorithm == "hicms":
        others += tms
    if algorithm != "ncms":
        others += [
            "algorithm.advantage=gae",
            "algorithm.gae_lambda=0.9",
            "algorithm.normalize_advantage=true",
        ]
    identities = {
        job_identity(compose(["+experiment=scalability", f"algorithm={algorithm}", *legacy, o]))
        for o in others
    }
    assert len(identities) == len(others) and job_identity(cfg) not in identities
    default = job_identity(compose(["+experiment=scalability", f"algorithm={algorithm}"]))
    readings = ["env.relay_credit=store_forward", "env.tms_aux_when=no_station"]
    assert default == job_identity(compose(["+experiment=scalability", f"algorithm={algorithm}", *readings]))
    assert default != job_identity(cfg)
    if algorithm != "hicms":  # no TMS: its reading is no part of the job
        same = job_identity(compose(["+experiment=scalability", f"algorithm={algorithm}", *legacy, *tms]))
        assert same == job_identity(cfg)


def test_ablation_variants_set_what_they_name(tmp_path):
    """Every variant of the K = 3 ablation composes to its algorithm and settings; "today" and the ICMS and
    IDMS references are the scalability sweep's K = 3 points under the old readings, HICMS's two changes
    together and the references under the paper's credit its K = 3 points under the defaults; three
    variants run through the report as series of one training-curve experiment."""
    _, jobs, sweeps = sweep_config("ablation_k3")
    assert (
        sweeps["scenario"] == ["k3"]
        and sweeps["mode"] == ["common", "burst"]
        and sweeps["seed"] == ["0", "1", "2"]
    )
    assert len(jobs) == 15 * 2 * 3
    keys = ("algorithm.name", "env.relay_credit", "env.tms_aux_when", "algorithm.advantage")
    keys += ("algorithm.normalize_advantage", "train.envs")
    today = ("hicms", "unconditional", "always", "td0", False, 4)
    expected = {
        "today": today,
        "credit_same_slot": ("hicms", "same_slot", *today[2:]),
        "credit_store_forward": ("hicms", "store_forward", *today[2:]),
        "tms_no_station": ("hicms", "unconditional", "no_station", *today[3:]),
        "gae": ("hicms", "unconditional", "always", "gae", False, 4),
        "normalized": ("hicms", "unconditional", "always", "td0", True, 4),
        "paper_cadence": (*today[:5], 1),
        "combined": ("hicms", "store_forward", "no_station", "gae", True, 1),
        "store_forward_no_station": ("hicms", "store_forward", "no_station", *today[3:]),
        # the TMS reading is not set for the structures without a TMS (and no part of their identity)
        "icms_today": ("icms", "unconditional", "no_station", *today[3:]),
        "idms_today": ("idms", "unconditional", "no_station", *today[3:]),
        "icms_credit_store_forward": ("icms", "store_forward", "no_station", *today[3:]),
        "idms_credit_store_forward": ("idms", "store_forward", "no_station", *today[3:]),
        "store_forward_no_station_gae": ("hicms", "store_forward", "no_station", "gae", False, 4),
        "icms_credit_store_forward_gae": ("icms", "store_forward", "no_station", "gae", False, 4),
    }
    assert sweeps["+variant"] == list(expected)
    point = ["+experiment=ablation_k3", "scenario=k3", "mode=common", "seed=0"]
    identities = {}
    for variant, values in expected.items():
        cfg = compose([*point, f"+variant={variant}"])
        assert tuple(OmegaConf.select(cfg, key) for key in keys) == values, variant
        identities[variant] = job_identity(cfg)
    assert len(set(identities.values())) == len(expected)
    scalability = ["+experiment=scalability", "scenario=k3", "mode=common", "seed=0"]
    legacy = ["env.relay_credit=unconditional", "env.tms_aux_when=always"]
    for variant, algorithm in (("today", "hicms"), ("icms_today", "icms"), ("idms_today", "idms")):
        assert identities[variant] == job_identity(compose([*scalability, f"algorithm={algorithm}", *legacy]))
    for variant, algorithm in (
        ("store_forward_no_station", "hicms"),
        ("icms_credit_store_forward", "icms"),
        ("idms_credit_store_forward", "idms"),
    ):
        assert identities[variant] == job_identity(compose([*scalability, f"algorithm={algorithm}"]))
    for num, variant in enumerate(("combined", "today", "icms_credit_store_forward")):
        overrides = ["+experiment=ablation_k3", f"+variant={variant}", "seed=0", *TINY]
        job = tmp_path / "runs" / "ablation_k3" / str(num)
        (job / ".hydra").mkdir(parents=True)
        (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
        record = run_point(compose(overrides), job, overrides)
        assert record["status"] == "ok" and len(record["history"]) == 1
    summary = make_report(tmp_path / "runs", tmp_path / "report")
    assert summary["problems"] == [] and summary["experiments"] == ["ablation_k3"]
    text = (tmp_path / "report" / "report.md").read_text()
    # the variants of one algorithm are series labelled by their variant
    assert "| mode.name | hicms [+variant=combined] | hicms [+variant=today] | icms |" in text
    assert "ablation_k3.png" in summary["files"]["png"]


def test_a_crowded_training_curve_plot_names_every_series_of_every_panel(tmp_path, monkeypatch):
    """The archived K = 3 ablation has more series than fit in a panel; with one variant's Mode 2 jobs taken
    away it is in one panel only: each series gets its own colour, and one legend beside the plots lists
    every panel's series once."""
    from matplotlib.figure import Figure

    from hicms.report.plots import MAX_SERIES_INSIDE

    saved = {}
    original = Figure.savefig

    def capture(fig, fh, **kwargs):
        saved[Path(fh.name).name] = fig
        return original(fig, fh, **kwargs)

    monkeypatch.setattr(Figure, "savefig", capture)
    shutil.copytree(
        Path(__file__).resolve().parent.parent / "docs" / "runs" / "ablation_k3", tmp_path / "runs"
    )
    for overrides in (tmp_path / "runs").glob("*/*/.hydra/overrides.yaml"):
        if {"mode=burst", "+variant=gae"} <= set(yaml.safe_load(overrides.read_text())):
            shutil.rmtree(overrides.parent.parent)
    make_report(tmp_path / "runs", tmp_path / "report")
    figure = next(fig for name, fig in saved.items() if "ablation_k3.png" in name)
    lines = {
        line.get_label(): line
        for ax in figure.axes
        for line in ax.get_lines()
        if not line.get_label().startswith("_")
    }
    common, burst = ({line.get_label() for line in ax.get_lines()} for ax in figure.axes)
    assert len(lines) > MAX_SERIES_INSIDE and common - burst == {"hicms [+variant=gae]"}
    legends = [ax.get_legend() for ax in figure.axes if ax.get_legend() is not None]
    assert len(legends) == 1
    named = [text.get_text() for text in legends[0].get_texts()]
    assert sorted(named) == sorted(lines) and len(named) == len(set(named))
    colours = {lines[name].get_color() for name in named}
    assert len(colours) == len(named)


def test_the_faults_sweep_spans_none_to_heavy_and_reports_its_points(tmp_path):
    """Intensity 0 is the fault-free network (the scalability table's K = 3 jobs, reused), 1 the heavy
    preset; a tiny run of two algorithms at two intensities goes through the report as one x axis."""
    _, jobs, sweeps = sweep_config("faults")
    assert sweeps["faults.intensity"] == ["0", "0.25", "0.5", "0.75", "1"] and sweeps["scenario"] == ["k3"]
    assert len(jobs) == 5 * 2 * 6 * 3
    point = ["scenario=k3", "mode=common", "algorithm=hicms", "seed=0"]
    zero = compose(["+experiment=faults", *point, "faults.intensity=0"])
    assert job_identity(zero) == job_identity(compose(["+experiment=scalability", *point]))
    heavy = compose(["+experiment=faults", *point, "faults.intensity=1"])
    assert env_setup(heavy).faults == env_setup(compose([*point, "faults=heavy"])).faults
    for num, (algorithm, intensity) in enumerate((a, i) for a in ("cgr", "hicms") for i in ("0", "1")):
        overrides = ["+experiment=faults", f"algorithm={algorithm}", f"faults.intensity={intensity}"]
        overrides += ["seed=0", *TINY]
        job = tmp_path / "runs" / "faults" / str(num)
        (job / ".hydra").mkdir(parents=True)
        (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
        record = run_point(compose(overrides), job, overrides)
        assert record["status"] == "ok" and record["x"] == float(intensity)
    summary = make_report(tmp_path / "runs", tmp_path / "report")
    assert summary["problems"] == [] and summary["experiments"] == ["faults"]
    assert "faults.png" in summary["files"]["png"]


def test_sweep_jobs_follow_the_command_line_and_pending_jobs_the_archive(tmp_path, capsys):
    """A command-line value of a swept key replaces the experiment's; a job counts as done when the archive
    holds a finished result of its identity, wherever and under whatever experiment it ran."""
    jobs = experiment.sweep_jobs(
        "sgl_rate", ["algorithm=ncms", "sgl.fixed_rate_mbps=20,40", "eval.episodes=5"]
    )
    assert len(jobs) == 2 * 3
    assert jobs[0] == [
        "algorithm=ncms",
        "sgl.fixed_rate_mbps=20",
        "seed=0",
        "+experiment=sgl_rate",
        "eval.episodes=5",
    ]
    assert {o for job in experiment.sweep_jobs("scalability") for o in job if o.startswith("algorithm=")} == {
        f"algorithm={a}" for a in ("hicms", "idms", "icms", "ncms", "bts", "cgr")
    }
    # the default point, archived from a scalability sweep, is the SGL-rate sweep's 60 Mbps
    done = tmp_path / "archive" / "k3" / "0" / "result.json"
    done.parent.mkdir(parents=True)
    done.write_text(
        json.dumps(
            {
                "status": "ok",
                "identity": job_identity(
                    compose(
                        [
                            "+experiment=scalability",
                            "scenario=k3",
                            "mode=common",
                            "algorithm=ncms",
                            "seed=1",
                            "eval.episodes=5",
                        ]
                    )
                ),
            }
        )
    )
    failed = tmp_path / "archive" / "k3" / "1" / "result.json"
    failed.parent.mkdir(parents=True)
    failed.write_text(
        json.dumps(
            {
                "status": "failed",
                "identity": job_identity(
                    compose(
                        [
                            "+experiment=sgl_rate",
                            "sgl.fixed_rate_mbps=60",
                            "algorithm=ncms",
                            "seed=2",
                            "eval.episodes=5",
                        ]
                    )
                ),
            }
        )
    )
    overrides = ["algorithm=ncms", "sgl.fixed_rate_mbps=20,60", "eval.episodes=5"]
    count, missing = experiment.pending_jobs(tmp_path / "archive", ["sgl_rate"], overrides)["sgl_rate"]
    assert count == 6 and len(missing) == 5
    assert ["algorithm=ncms", "sgl.fixed_rate_mbps=60", "seed=1"] not in [job[:3] for job in missing]
    assert (
        report_main(
            [str(tmp_path / "archive"), "--pending", "sgl_rate", *(f"--override={o}" for o in overrides)]
        )
        == 0
    )
    assert "| sgl_rate | 6 | 1 | 5 | ncms 5 |" in capsys.readouterr().out
    assert report_main([str(tmp_path / "archive"), "--pending", "sgl_rates"]) == 2
    assert "experiment='sgl_rates'" in capsys.readouterr().err
    # jobs without an algorithm override are labelled by their variant, else by the default algorithm
    assert report_main([str(tmp_path / "archive"), "--pending", "ablation_k3", "--override=mode=common"]) == 0
    table = capsys.readouterr().out
    assert "+variant=icms_today 3, +variant=idms_credit_store_forward 3," in table
    assert "| ablation_k3 | 45 | 0 | 45 |" in table


def test_the_bounds_options_are_no_part_of_a_jobs_identity():
    """No training or evaluation reads ``bound:``: a job under other bound options (or a configuration from
    before an option existed) is the same job."""
    cfg = compose(["+experiment=scalability", "algorithm=cgr"])
    older = OmegaConf.create(OmegaConf.to_container(cfg, resolve=False))
    for key in ("rel_gap", "smoothing", "link_price_steps"):
        del older.bound[key]
    assert job_identity(cfg) == job_identity(older)
    assert job_identity(cfg) == job_identity(
        compose(
            ["+experiment=scalability", "algorithm=cgr", "bound.rel_gap=0.01", "bound.link_price_steps=0"]
        )
    )
    assert job_identity(cfg) != job_identity(compose(["+experiment=scalability", "algorithm=cgr", "seed=1"]))


def test_an_archived_result_is_found_under_todays_identity_of_its_config(tmp_path, monkeypatch):
    """A result records the identity of the rules it ran under; after a key joins ``IDENTITY_DEFAULTS`` its
    saved config still identifies it as today's job, unless it ran under another results version."""
    point = ["+experiment=sgl_rate", "algorithm=ncms", "seed=0", *TINY]
    cfg = compose(point)
    for version, found in ((None, True), (experiment_job.RESULTS_VERSION, True), (99, False)):
        archive = tmp_path / f"archive_{version}"
        job = archive / "sweep" / "0"
        record = {**run_point(cfg, job, point), "identity": "recorded-under-older-rules"}
        record.pop("results_version")
        if version is not None:
            record["results_version"] = version
        (job / "result.json").write_text(json.dumps(record))
        (job / ".hydra").mkdir()
        OmegaConf.save(cfg, job / ".hydra" / "config.yaml")
        (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(point))
        taken = run_point(
            compose([*point, f"train.reuse_from={archive}"]), tmp_path / f"job_{version}", point
        )
        assert ("reused_from" in taken) is found


def test_a_relaunched_job_folder_never_takes_its_old_result_for_another_configuration(tmp_path, monkeypatch):
    """A sweep launched again into the same folder with a changed configuration (here an edited value under
    the same overrides) has Hydra's new config in the job folder before the job runs: the old result,
    recorded under the old identity, does not stand for the new job."""
    point = ["+experiment=sgl_rate", "algorithm=ncms", "seed=0", *TINY]
    job = tmp_path / "sweep" / "0"
    run_point(compose(point), job, point)
    changed = compose([*point, "resources.cs_battery_kj=150", "train.resume=true"])
    (job / ".hydra").mkdir()
    OmegaConf.save(changed, job / ".hydra" / "config.yaml")
    (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(point))

    def evaluated_again(*args, **kwargs):
        raise RuntimeError("evaluated again")

    monkeypatch.setattr(experiment_job, "evaluate", evaluated_again)
    with pytest.raises(RuntimeError, match="evaluated again"):
        run_point(changed, job, point)


def test_a_job_takes_an_archived_result_of_the_same_configuration(tmp_path, monkeypatch):
    """``train.reuse_from`` finds a finished result whose whole configuration matches (here one of another
    experiment, whose own labels do not count), relabels it, and never takes one that differs."""
    point = ["algorithm=ncms", "seed=0", *TINY]
    archive = tmp_path / "archive"
    first = run_point(
        compose(["+experiment=sgl_rate", *point]), archive / "sweep" / "0", ["+experiment=sgl_rate", *point]
    )

    def no_evaluation(*args, **kwargs):
        raise RuntimeError("evaluated again")

    monkeypatch.setattr(experiment_job, "evaluate", no_evaluation)
    reuse = [f"train.reuse_from={archive}", "train.progress=true"]  # neither changes the result
    overrides = ["+experiment=battery", *point, *reuse]
    taken = run_point(compose(overrides), tmp_path / "job", overrides)
    assert taken["episodes"] == first["episodes"] and taken["identity"] == first["identity"]
    assert (taken["experiment"], taken["overrides"]) == ("battery", overrides)
    assert taken["reused_from"] == str(archive / "sweep" / "0" / "result.json")
    assert json.loads((tmp_path / "job" / "result.json").read_text()) == taken
    for changed in ("eval.episodes=2", "seed=1", "mode=burst"):
        other = ["+experiment=battery", *point, *reuse, changed]
        with pytest.raises(RuntimeError, match="evaluated again"):
            run_point(compose(other), tmp_path / "other", other)


def test_paper_table_mode2_splits_add_up_but_for_the_papers_own_slip():
    # copied as published: the paper's K = 5 HICMS Mode 2 entry reads 17070 (12701/4377), which sums to 17078
    off = {
        (k, a)
        for k, row in SCALABILITY["burst"].items()
        for a, v in row.items()
        if v.common + v.burst != v.total
    }
    assert off == {(5, "hicms")}
    assert SCALABILITY["common"][3]["hicms"].total == 10927


# ------------------------------------------------------------------------------------------ end to end, tiny
# a tiny sgl_rate sweep of two jobs, learned and rule-based, to be given its seeds and launcher
SGL_SWEEP = ["algorithm=hicms,ncms", "sgl.fixed_rate_mbps=60"]


def run_sweep(sweep_dir: Path, *overrides: str, env: dict[str, str] | None = None) -> None:
    """``python -m hicms.experiment OVERRIDES`` at TINY's budget into ``sweep_dir``, in a process of its own
    as a user runs it (the task function is ``__main__``'s, which launchers that pickle it must carry)."""
    cmd = [sys.executable, "-m", "hicms.experiment", f"hydra.sweep.dir={sweep_dir}", *overrides, *TINY]
    env = dict(os.environ, PYTHONPATH=str(REPO), **(env or {}))
    done = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory):
    """One multirun through Hydra (2 jobs in parallel on the joblib launcher, whose workers unpickle the task)
    and a direct job per point of POINTS."""
    root = tmp_path_factory.mktemp("runs")
    run_sweep(
        root / "sgl_rate",
        "+experiment=sgl_rate",
        *SGL_SWEEP,
        "seed=0",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
    )
    for name, points in POINTS.items():
        for num, point in enumerate(points):
            overrides = [f"+experiment={name}", *point, "seed=0", *TINY]
            job = root / f"direct_{name}" / str(num)
            (job / ".hydra").mkdir(parents=True)
            (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
            run_point(compose(overrides), job, overrides)
    return root


def test_tiny_sweeps_run_through_the_report(tiny_runs, tmp_path):
    summary = make_report(tiny_runs, tmp_path / "report")
    assert summary["problems"] == []
    assert summary["experiments"] == EXPERIMENTS  # in the paper's order
    pngs = set(summary["files"]["png"])
    assert {
        "convergence.png",
        "sgl_rate.png",
        "battery.png",
        "cm_count.png",
        "scalability.png",
        "burst_rate_cms_gain.png",
        "burst_rate_cross_domain.png",
        "burst_survival_cms_gain.png",
    } <= pngs
    for png in pngs:
        assert (tmp_path / "report" / png).read_bytes()[:4] == b"\x89PNG"
    text = (tmp_path / "report" / "report.md").read_text()
    for name in EXPERIMENTS:
        assert f"## {name}:" in text
    assert "Beside the paper's table" in text and "| 2 |" in text
    result = json.loads((tiny_runs / "sgl_rate" / "0" / "result.json").read_text())
    assert result["status"] == "ok" and result["experiment"] == "sgl_rate" and len(result["history"]) == 1
    assert "algorithm=hicms" in result["overrides"] and result["x"] == 60
    # each result names the code that made it (this checkout's commit), and the report counts them
    assert result["code"] == experiment.code_commit()
    if (REPO / ".git").exists():
        assert re.fullmatch(r"[0-9a-f]{40}( \(with uncommitted changes\))?", result["code"])
    assert f"Code of the runs: `{result['code']}` (4 jobs).\n" in text


def test_a_planned_job_without_a_folder_is_named(tiny_runs, tmp_path):
    copy = tmp_path / "runs"
    shutil.copytree(tiny_runs / "sgl_rate", copy / "sgl_rate")
    shutil.rmtree(copy / "sgl_rate" / "1")
    summary = make_report(copy, tmp_path / "report")
    assert any(
        "runs/sgl_rate/1" in p and "not started" in p and "algorithm=ncms" in p for p in summary["problems"]
    )


def files_under(folder: Path) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_sweeps_of_two_machines_merge_into_one_archive(tiny_runs, tmp_path, monkeypatch, capsys):
    """docs/experiments.md's sweep across machines: tiny_runs' sweep (seed 0) and another machine's of the
    same points at seed 1, each archived into a folder of its own under one archive, give one report whose
    cells hold both seeds, and a sweep of both seeds against the archive runs nothing again. Both sweeps
    have jobs 0 and 1: the second archived into the first one's folder is refused, and nothing copied."""
    other = tmp_path / "other_machine" / "sgl_rate"
    run_sweep(other, "+experiment=sgl_rate", *SGL_SWEEP, "seed=1")
    archive = tmp_path / "archive"
    assert report_main([str(tiny_runs / "sgl_rate"), "--archive", str(archive / "one")]) == 0
    kept = files_under(archive)
    assert report_main([str(other), "--archive", str(archive / "one")]) == 2
    err = capsys.readouterr().err
    assert "would replace files of other jobs or sweeps there" in err and "nothing was copied" in err
    assert files_under(archive) == kept
    assert report_main([str(other), "--archive", str(archive / "two")]) == 0

    # the archive's provenance: one row per sweep folder, its command line, all its jobs finished, its code
    assert report_main([str(archive), "--manifest"]) == 0
    table = [line for line in (archive / "MANIFEST.md").read_text().splitlines() if line.startswith("| ")]
    rows = {line.split(" | ")[0].removeprefix("| "): line.split(" | ") for line in table[1:]}
    assert sorted(rows) == ["archive/one", "archive/two"]
    assert "`seed=1`" in rows["archive/two"][2] and "`seed=1`" not in rows["archive/one"][2]
    for cells in rows.values():
        assert cells[1] == "sgl_rate" and cells[3] == cells[4] and cells[5:7] == ["0", "0"]
        assert cells[7].startswith(str(experiment.code_commit())[:12])

    summary = make_report(archive, tmp_path / "report")
    assert summary["problems"] == [] and summary["experiments"] == ["sgl_rate"]
    rows = {(r["series"], r["metric"]): r for r in read_csv(tmp_path / "report" / "sgl_rate.csv")}
    for algorithm in ("hicms", "ncms"):
        row = rows[(algorithm, "completed")]
        assert (row["n_seeds"], row["expected_seeds"], row["status"]) == ("2", "2", "ok")

    def ran(*args, **kwargs):
        raise RuntimeError("ran again")

    monkeypatch.setattr(experiment_job, "train", ran)
    monkeypatch.setattr(experiment_job, "evaluate", ran)
    sweep = [*SGL_SWEEP, "seed=0,1", *TINY]
    assert experiment.pending_jobs(archive, ["sgl_rate"], sweep)["sgl_rate"] == (4, [])
    sources = set()
    for num, job in enumerate(experiment.sweep_jobs("sgl_rate", [*sweep, f"train.reuse_from={archive}"])):
        taken = run_point(compose(job), tmp_path / "reuse" / str(num), job)
        sources.add(Path(taken["reused_from"]).relative_to(archive.resolve()).parts[0])
    assert num == 3 and sources == {"one", "two"}


# ------------------------------------------------------------------------------------------ fixture runs
def fake_job(
    folder: Path,
    experiment: str,
    algorithm: str,
    seed: int,
    x,
    completed: list[int],
    status="ok",
    panel=None,
    scenario="k3",
    mode="common",
    x_override=None,
    extra=(),
    per_domain=None,
    history=(0.5,),
):
    """A job folder as hicms.experiment leaves it, with known numbers (``completed`` per evaluation
    episode, ``per_domain`` in each episode when given, ``history`` the training MCR per episode); status None
    leaves a folder without result.json."""
    x_override = x_override or f"sgl.fixed_rate_mbps={x}"
    overrides = [f"algorithm={algorithm}", x_override, f"seed={seed}", f"+experiment={experiment}", *extra]
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    if status is None:
        return
    episodes = [
        {
            "seed": 1000 + 100 * seed + i,
            "completed": c,
            "completed_common": c,
            "completed_burst": 0,
            "mcr": c / max(100, c),  # a rate, as the env reports it
            "generated": max(100, c),
            **({"per_domain": per_domain} if per_domain is not None else {}),
        }
        for i, c in enumerate(completed)
    ]
    result = {
        "experiment": experiment,
        "overrides": overrides,
        "algorithm": algorithm,
        "scenario": scenario,
        "mode": mode,
        "n_domains": int(scenario[1:]),
        "seed": seed,
        "x": x,
        "panel": panel,
        "status": status,
    }
    if status == "ok":
        result.update(episodes=episodes, history=[{"episode": i, "mcr": m} for i, m in enumerate(history)])
    else:
        result.update(error="RuntimeError: boom")
    (folder / "result.json").write_text(json.dumps(result))


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_report_recomputes_means_and_t_intervals(tmp_path):
    runs = tmp_path / "runs"
    per_seed = {0: [10, 12], 1: [20], 2: [14, 16]}  # seed means 11, 20, 15
    for seed, completed in per_seed.items():
        fake_job(runs / "sweep" / f"h{seed}", "sgl_rate", "hicms", seed, 20, completed)
        fake_job(runs / "sweep" / f"n{seed}", "sgl_rate", "ncms", seed, 20, [70])
    make_report(runs, tmp_path / "report")
    rows = {(r["series"], r["metric"]): r for r in read_csv(tmp_path / "report" / "sgl_rate.csv")}
    values = [11.0, 20.0, 15.0]
    mean = sum(values) / 3
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / 2)
    half = stats.t.ppf(0.975, 2) * sd / math.sqrt(3)
    hicms = rows[("hicms", "completed")]
    assert float(hicms["mean"]) == pytest.approx(mean, rel=1e-12)
    assert float(hicms["ci95"]) == pytest.approx(half, rel=1e-12)
    # Student's t for 2 degrees of freedom in closed form: t_p = (2p - 1) sqrt(2 / (4 p (1 - p)))
    assert half == pytest.approx(0.95 * math.sqrt(2 / (4 * 0.975 * 0.025)) * sd / math.sqrt(3), rel=1e-12)
    assert float(rows[("hicms", "mcr")]["mean"]) == pytest.approx(mean / 100, rel=1e-12)
    assert (hicms["n_seeds"], hicms["status"]) == ("3", "ok")
    assert float(rows[("ncms", "completed")]["ci95"]) == 0.0
    text = (tmp_path / "report" / "report.md").read_text()
    assert f"| 20 | {mean:.0f} ± {half:.0f} | 70 ± 0 |" in text
    # beside each metric's table, HICMS over every baseline: (46 / 3) / 70
    ratios = text.split("**completed: HICMS / baseline**")[1].split("**")[0]
    assert "| sgl.fixed_rate_mbps | ncms |" in ratios and "| 20 | 0.219 |" in ratios


def test_peak_and_last_of_a_training_curve_by_hand():
    # 50 episodes at 0.9 then 50 at 0.8: every 25-episode window within the first half peaks at 0.9
    assert peak_and_last([0.9] * 50 + [0.8] * 50) == pytest.approx((0.9, 0.8), abs=1e-12)
    # the best 25-episode window is the block of 0.95; the last 50 are 5 of it and 45 of 0.94
    curve = [0.5] * 30 + [0.95] * 25 + [0.94] * 45
    assert peak_and_last(curve) == pytest.approx((0.95, (5 * 0.95 + 45 * 0.94) / 50), abs=1e-12)
    # a window straddling two blocks: 0.0 x 24, then 1.0 x 26: the peak is the last 25 (all 1.0), the
    # window one earlier is 24/25
    assert peak_and_last([0.0] * 24 + [1.0] * 26)[0] == pytest.approx(1.0, abs=1e-12)
    # shorter than the window: the whole curve's mean, for both
    assert peak_and_last([0.2, 0.4]) == pytest.approx((0.3, 0.3), abs=1e-12)


def test_unlearning_is_tabulated_for_learned_algorithms_only(tmp_path):
    runs = tmp_path / "runs"
    curves = {0: [0.9] * 50 + [0.8] * 50, 1: [0.5] * 30 + [0.95] * 25 + [0.94] * 45}
    for seed, curve in curves.items():
        fake_job(runs / "sweep" / f"h{seed}", "sgl_rate", "hicms", seed, 20, [10], history=curve)
        fake_job(runs / "sweep" / f"n{seed}", "sgl_rate", "ncms", seed, 20, [7], history=())
    make_report(runs, tmp_path / "report")
    rows = {r["metric"]: r for r in read_csv(tmp_path / "report" / "sgl_rate_learning.csv")}
    assert {r["series"] for r in read_csv(tmp_path / "report" / "sgl_rate_learning.csv")} == {"hicms"}
    peaks, lasts = [0.9, 0.95], [0.8, (5 * 0.95 + 45 * 0.94) / 50]
    assert float(rows["train_peak"]["mean"]) == pytest.approx(sum(peaks) / 2, abs=1e-12)
    assert float(rows["train_last50"]["mean"]) == pytest.approx(sum(lasts) / 2, abs=1e-12)
    # seed 0 drops by 0.1 (unlearns), seed 1 by 0.009 (within the 0.015 tolerance)
    assert float(rows["train_peak"]["max_drop"]) == pytest.approx(0.1, abs=1e-12)
    assert rows["train_peak"]["unlearning_seeds"] == "1"
    # two seeds: the t-interval's half-width is t(0.975, 1) |a - b| / 2
    peak_ci, last_ci = (stats.t.ppf(0.975, 1) * abs(v[0] - v[1]) / 2 for v in (peaks, lasts))
    assert float(rows["train_last50"]["ci95"]) == pytest.approx(last_ci, rel=1e-9)
    text = (tmp_path / "report" / "report.md").read_text()
    line = f"| 20 | hicms | 0.9250 ± {peak_ci:.4f} | {sum(lasts) / 2:.4f} ± {last_ci:.4f} | 0.1000 | 1/2 |"
    assert line in text


def test_extra_metrics_are_tabulated_where_the_runs_recorded_them(tmp_path, capsys):
    runs = tmp_path / "runs"
    for seed in range(3):
        fake_job(
            runs / "sweep" / f"h{seed}",
            "sgl_rate",
            "hicms",
            seed,
            20,
            [10],
            per_domain={"D2": {"completed": 4 + 2 * seed}},
        )
        fake_job(runs / "sweep" / f"n{seed}", "sgl_rate", "ncms", seed, 20, [7])
    make_report(runs, tmp_path / "report", ["per_domain.D2.completed"])
    rows = [
        r for r in read_csv(tmp_path / "report" / "sgl_rate.csv") if r["metric"] == "per_domain.D2.completed"
    ]
    assert [(r["series"], float(r["mean"])) for r in rows] == [("hicms", 6.0)]
    text = (tmp_path / "report" / "report.md").read_text()
    assert "**per_domain.D2.completed**" in text and "| 20 | 6.00 ± 4.97 |  |" in text
    # a field no run recorded is named, not tabulated as blanks
    assert report_main([str(runs), "--out", str(tmp_path / "r2"), "--metric", "per_domain.D9.completed"]) == 2
    assert "'per_domain.D9.completed'" in capsys.readouterr().err


def test_a_finished_run_missing_one_of_its_metrics_is_named(tmp_path, capsys):
    """Every job records its experiment's metrics, so a result.json without one is corrupt: the report names
    the job and the metric instead of a bare KeyError or an average over the rest."""
    runs = tmp_path / "runs"
    for seed in range(3):
        fake_job(runs / "sweep" / f"h{seed}", "sgl_rate", "hicms", seed, 20, [10])
    corrupt = runs / "sweep" / "h1" / "result.json"
    record = json.loads(corrupt.read_text())
    del record["episodes"][0]["mcr"]
    corrupt.write_text(json.dumps(record))
    assert report_main([str(runs), "--out", str(tmp_path / "report")]) == 2
    err = capsys.readouterr().err
    assert "sweep/h1" in err and "'mcr'" in err


def test_sweeps_linked_into_the_runs_folder_are_reported(tmp_path):
    """Sweep folders kept elsewhere count once each through symbolic links, even a link that loops back."""
    elsewhere = tmp_path / "elsewhere"
    for seed in range(3):
        fake_job(elsewhere / "sweep" / f"h{seed}", "sgl_rate", "hicms", seed, 20, [10 + seed])
    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "linked").symlink_to(elsewhere / "sweep", target_is_directory=True)
    (elsewhere / "sweep" / "loop").symlink_to(runs, target_is_directory=True)
    make_report(runs, tmp_path / "report")
    rows = {(r["series"], r["metric"]): r for r in read_csv(tmp_path / "report" / "sgl_rate.csv")}
    assert (rows[("hicms", "completed")]["n_seeds"], rows[("hicms", "completed")]["mean"]) == ("3", "11.0")


def test_an_archive_of_the_runs_gives_the_same_report(tmp_path):
    """``--archive`` copies the result files, linked sweeps included, and nothing else; the report of the
    archive has the same tables."""
    runs, elsewhere = tmp_path / "runs", tmp_path / "elsewhere"
    for seed in range(3):
        fake_job(runs / "sweep" / f"h{seed}", "sgl_rate", "hicms", seed, 20, [10 + seed, 11])
        fake_job(elsewhere / "sweep" / f"n{seed}", "sgl_rate", "ncms", seed, 20, [7 + seed])
    (runs / "sweep" / "h0" / "checkpoint.pt").write_bytes(b"weights")
    (runs / "linked").symlink_to(elsewhere / "sweep", target_is_directory=True)
    assert report_main([str(runs), "--archive", str(tmp_path / "archive")]) == 0
    copied = sorted(
        p.relative_to(tmp_path / "archive").as_posix()
        for p in (tmp_path / "archive").rglob("*")
        if p.is_file()
    )
    assert copied == sorted(
        [f"sweep/h{s}/{f}" for s in range(3) for f in ("result.json", ".hydra/overrides.yaml")]
        + [f"linked/n{s}/{f}" for s in range(3) for f in ("result.json", ".hydra/overrides.yaml")]
    )
    make_report(runs, tmp_path / "report")
    make_report(tmp_path / "archive", tmp_path / "report_of_archive")
    assert read_csv(tmp_path / "report" / "sgl_rate.csv") == read_csv(
        tmp_path / "report_of_archive" / "sgl_rate.csv"
    )


def test_archiving_a_sweep_again_replaces_its_own_jobs_only(tmp_path, capsys):
    """A sweep archived again once its failed job reran ok replaces that job's files; another sweep laid out
    alike (job folder 0 of another seed) is refused whole, before anything is copied."""
    runs, other, archive = tmp_path / "runs", tmp_path / "other", tmp_path / "archive"
    fake_job(runs / "0", "sgl_rate", "hicms", 0, 20, [10], status="failed")
    fake_job(runs / "1", "sgl_rate", "ncms", 0, 20, [7])
    assert report_main([str(runs), "--archive", str(archive)]) == 0
    shutil.rmtree(runs / "0")
    fake_job(runs / "0", "sgl_rate", "hicms", 0, 20, [10], extra=("train.resume=true",))
    assert report_main([str(runs), "--archive", str(archive)]) == 0
    assert json.loads((archive / "0" / "result.json").read_text())["status"] == "ok"
    fake_job(other / "0", "sgl_rate", "hicms", 1, 20, [12])
    fake_job(other / "1", "sgl_rate", "ncms", 0, 20, [7])  # the same job as runs/1
    kept = files_under(archive)
    assert report_main([str(other), "--archive", str(archive)]) == 2
    err = capsys.readouterr().err
    assert f"there (2, e.g. {archive / '0' / 'result.json'}); nothing was copied" in err
    assert files_under(archive) == kept


def test_a_resumed_sweeps_multirun_file_replaces_its_archived_one(tmp_path, capsys):
    """A sweep resumed under code whose configuration gained keys rewrites its multirun.yaml; it plans the same
    jobs, so archiving it again replaces the archived one, where a sweep of other jobs is refused."""
    runs, archive = tmp_path / "runs", tmp_path / "archive"
    fake_job(runs / "0", "sgl_rate", "ncms", 0, 20, [7])

    def multirun(params: dict, **config) -> None:
        sweeper = {"_target_": "hydra._internal.core_plugins.basic_sweeper.BasicSweeper", "params": params}
        record = {"hydra": {"sweeper": sweeper, "overrides": {"task": ["+experiment=sgl_rate"]}}, **config}
        (runs / "multirun.yaml").write_text(yaml.safe_dump(record))

    multirun({"algorithm": "ncms", "seed": "0,1"})
    assert report_main([str(runs), "--archive", str(archive)]) == 0
    multirun({"algorithm": "ncms", "seed": "0,1"}, faults={"name": "none"})
    assert report_main([str(runs), "--archive", str(archive)]) == 0
    assert "faults" in yaml.safe_load((archive / "multirun.yaml").read_text())
    multirun({"algorithm": "ncms", "seed": "0,1,2"})
    assert report_main([str(runs), "--archive", str(archive)]) == 2
    assert "multirun.yaml" in capsys.readouterr().err


def test_a_job_that_took_its_result_from_the_archive_leaves_the_archived_original(tmp_path):
    runs, archive = tmp_path / "runs", tmp_path / "archive"
    fake_job(runs / "0", "sgl_rate", "ncms", 0, 20, [7])
    assert report_main([str(runs), "--archive", str(archive)]) == 0
    original = (archive / "0" / "result.json").read_bytes()
    record = json.loads(original)
    record["reused_from"] = str(archive / "0" / "result.json")  # what train.reuse_from=ARCHIVE writes
    (runs / "0" / "result.json").write_text(json.dumps(record))
    assert report_main([str(runs), "--archive", str(archive)]) == 0
    assert (archive / "0" / "result.json").read_bytes() == original


def test_a_series_keeps_its_label_where_it_is_alone_at_an_x(tmp_path):
    """HICMS under a variant at one x only: at that x the two HICMS series are told apart by the variant, and
    at the other x the plain runs are the same "default" series, not a third one; IDMS, one series with jobs
    still to start, stays unlabelled."""
    runs = tmp_path / "runs"
    for seed in range(2):
        for x in (20, 60):
            fake_job(runs / f"h{x}_{seed}", "sgl_rate", "hicms", seed, x, [10 + seed])
        fake_job(runs / f"v{seed}", "sgl_rate", "hicms", seed, 60, [12], extra=("+variant=lookahead",))
        fake_job(runs / f"i{seed}", "sgl_rate", "idms", seed, 20, [9])
    # jobs not started yet have no x: that they differ (in their x) sets no series apart
    for x in (60, 100):
        fake_job(runs / f"idle{x}", "sgl_rate", "idms", 0, x, [], status=None)
    make_report(runs, tmp_path / "report")
    series = {r["series"] for r in read_csv(tmp_path / "report" / "sgl_rate.csv")}
    assert series == {"hicms [default]", "hicms [+variant=lookahead]", "idms"}


def test_failed_and_missing_runs_are_named_and_not_averaged(tmp_path):
    runs = tmp_path / "runs"
    sweep = runs / "sgl_sweep"
    for seed in (0, 1, 2):
        fake_job(sweep / f"a{seed}", "sgl_rate", "hicms", seed, 20, [10 + seed])
    fake_job(sweep / "b0", "sgl_rate", "hicms", 0, 60, [30])
    fake_job(sweep / "b1", "sgl_rate", "hicms", 1, 60, [31], status="failed")
    fake_job(sweep / "b2", "sgl_rate", "hicms", 2, 60, [32], status=None)  # a folder without result.json
    fake_job(sweep / "c0", "sgl_rate", "idms", 0, 20, [5])
    fake_job(sweep / "c1", "sgl_rate", "idms", 1, 20, [6])  # idms seed 2: no folder at all
    summary = make_report(runs, tmp_path / "report")
    problems = "\n".join(summary["problems"])
    assert "`runs/sgl_sweep/b1`" in problems and "failed: RuntimeError: boom" in problems
    assert "`runs/sgl_sweep/b2`" in problems and "no result.json" in problems
    assert "idms (x=20): seed 2: no job folder" in problems
    rows = {
        (r["series"], r["x"]): r
        for r in read_csv(tmp_path / "report" / "sgl_rate.csv")
        if r["metric"] == "completed"
    }
    assert rows[("hicms", "20")]["status"] == "ok"
    for key, n in ((("hicms", "60"), "1"), (("idms", "20"), "2")):
        assert rows[key]["status"] == "incomplete" and rows[key]["mean"] == "" and rows[key]["n_seeds"] == n
    text = (tmp_path / "report" / "report.md").read_text()
    assert "## Incomplete runs" in text
    assert "incomplete (1/3 seeds)" in text and "incomplete (2/3 seeds)" in text
    assert report_main([str(runs), "--out", str(tmp_path / "r2"), "--check"]) == 1
    assert report_main([str(runs), "--out", str(tmp_path / "r2")]) == 0


def test_a_rerun_of_a_failed_point_completes_its_cell(tmp_path):
    runs = tmp_path / "runs"
    for seed in (0, 1, 2):
        fake_job(
            runs / "sweep" / f"a{seed}",
            "sgl_rate",
            "hicms",
            seed,
            20,
            [10],
            status="failed" if seed else "ok",
        )
    for seed in (1, 2):  # rerun elsewhere, resuming, reusing an archive: still the same sweep point
        fake_job(
            runs / "rerun" / f"a{seed}",
            "sgl_rate",
            "hicms",
            seed,
            20,
            [10],
            extra=("train.resume=true", f"train.reuse_from={tmp_path / 'archive'}"),
        )
    summary = make_report(runs, tmp_path / "report")
    assert summary["problems"] == []
    text = (tmp_path / "report" / "report.md").read_text()
    assert "replaces" in text and "`runs/sweep/a1`" in text and "| 20 | 10 ± 0 |" in text


def test_scalability_beside_the_paper_with_ratios_and_bound(tmp_path):
    runs = tmp_path / "runs"
    for seed in (0, 1, 2):
        for algorithm, completed in (("hicms", 200), ("idms", 100), ("cgr", 150)):
            fake_job(
                runs / "scal" / f"{algorithm}{seed}",
                "scalability",
                algorithm,
                seed,
                "k2",
                [completed],
                panel="common",
                scenario="k2",
                x_override="scenario=k2",
            )
    bound = runs / "bounds" / "0"
    (bound / ".hydra").mkdir(parents=True)
    (bound / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(["scenario=k2", "seed=1000"]))
    (bound / "bound.json").write_text(
        json.dumps({"scenario": "k2", "mode": "common", "seed": 1000, "bound_completed": 400.0})
    )
    make_report(runs, tmp_path / "report")
    rows = {r["series"]: r for r in read_csv(tmp_path / "report" / "scalability_vs_paper.csv")}
    assert float(rows["hicms"]["paper"]) == 5395 and float(rows["hicms"]["ours_mean"]) == 200
    assert float(rows["hicms/idms"]["ours_mean"]) == 2.0
    assert float(rows["hicms/idms"]["paper"]) == pytest.approx(5395 / 3977)
    assert rows["hicms/cgr"]["paper"] == "" and float(rows["hicms/cgr"]["ours_mean"]) == pytest.approx(4 / 3)
    bounds = read_csv(tmp_path / "report" / "scalability_bound.csv")
    hicms = next(r for r in bounds if r["series"] == "hicms")
    # seed 0 evaluates the bound's draw (1000): 50 %; seeds 1 and 2 drew others and use the mean bound
    assert float(hicms["percent_of_bound"]) == pytest.approx(50.0)
    text = (tmp_path / "report" / "report.md").read_text()
    assert "HICMS/idms ours" in text and "2.000 | 1.357" in text
    # the archive keeps the bound runs: its report has the same shares
    assert report_main([str(runs), "--archive", str(tmp_path / "archive")]) == 0
    assert (tmp_path / "archive" / "bounds" / "0" / "bound.json").is_file()
    make_report(tmp_path / "archive", tmp_path / "report_of_archive")
    assert read_csv(tmp_path / "report_of_archive" / "scalability_bound.csv") == bounds


def test_a_bound_run_meets_the_jobs_of_its_problem_however_each_names_it(tmp_path):
    """The faults experiment sets ``faults: heavy`` in its file, a bound run on its command line: their saved
    configs define the same problem, so the bound's share is tabulated; another intensity is another problem."""
    from hicms.report.tables import problem_key

    job, bound, other = tmp_path / "job", tmp_path / "bound", tmp_path / "other"
    for folder, overrides in (
        (job, ["+experiment=faults", "algorithm=ncms", "faults.intensity=0.5"]),
        (bound, ["faults=heavy", "faults.intensity=0.5", "seed=1000"]),
        (other, ["faults=heavy", "faults.intensity=0.75", "seed=1000"]),
    ):
        (folder / ".hydra").mkdir(parents=True)
        OmegaConf.save(compose(overrides), folder / ".hydra" / "config.yaml")
    assert problem_key(job, ["faults.intensity=0.5"]) == problem_key(
        bound, ["faults=heavy", "faults.intensity=0.5"]
    )
    assert problem_key(other, []) != problem_key(bound, [])
    # an inactive fault model is the fault-free network, whatever its preset
    for folder, overrides in ((job, ["faults=heavy", "faults.intensity=0"]), (bound, [])):
        OmegaConf.save(compose(overrides), folder / ".hydra" / "config.yaml")
    assert problem_key(job, []) == problem_key(bound, [])


def test_a_report_needs_runs_and_says_when_it_has_no_bounds(tmp_path, tiny_runs, capsys):
    """A folder without a job (a mistyped RUNS_DIR) is an error, not an empty evaluation that passes --check."""
    (tmp_path / "empty" / "notes").mkdir(parents=True)
    assert report_main([str(tmp_path / "empty"), "--check"]) == 2
    assert capsys.readouterr().err == (
        f"python -m hicms.report: error: RUNS_DIR={str(tmp_path / 'empty')!r}: no job or sweep folder of "
        "python -m hicms.experiment under it\n"
    )
    assert not (tmp_path / "empty" / "report").exists()
    assert report_main([str(tmp_path / "nowhere")]) == 2
    summary = make_report(tiny_runs, tmp_path / "report")
    assert summary["experiments"] and "No bound.json" in (tmp_path / "report" / "report.md").read_text()


def test_report_values_sort_with_their_numbers_read_as_numbers():
    """Scenario names and a bound table's problem overrides sort by their numbers, decimals included (the
    faults table lists intensity 0, 0.25, 0.5, 0.75, 1 in that order), and modes common before burst."""
    from hicms.report.cells import natural_key, sort_values

    labels = [f"faults.intensity={x} faults=heavy" for x in ("0.5", "0", "0.25", "1", "0.75")]
    assert sorted(labels, key=natural_key) == [labels[i] for i in (1, 2, 0, 4, 3)]
    assert sort_values(["k10", "k2", "k3"]) == ["k2", "k3", "k10"]
    assert sort_values(["burst", "common"]) == ["common", "burst"]
