"""Bad input, as a user who makes mistakes gives it: every entry point ends with a short message that names the
key or file and a non-zero exit, no traceback; every bad value is refused before any work; no run resumes or
evaluates another run's checkpoint; an interrupted run leaves no stale or doubled output."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from conftest import SMALL

from hicms.atomic import write_json
from hicms.checkpoint import CheckpointError
from hicms.config import ConfigError, compose, plan_config
from hicms.experiment.evaluate import evaluate
from hicms.experiment.train import train
from hicms.network.contact_plan import build_contact_plan
from hicms.run_config import check_run

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize(
    ("overrides", "entry", "message"),
    [
        (["device=mps"], "evaluate", "device='mps': must be cpu, cuda or cuda:N"),
        (["device=tpu"], "evaluate", "device='tpu': not a device name"),
        (["device=gpu0"], "evaluate", "device='gpu0': not a device name"),
        (["torch_threads=0"], "train", "torch_threads=0: must be a positive count"),
        (["seed=-3"], "train", "seed=-3: must lie in [0, 2**32)"),
        (["+foo=1"], "train", "foo: unknown key"),
        (["+train.epochs=9"], "train", "train.epochs: unknown key"),
        (["+eval.sampling=greedy"], "evaluate", "eval.sampling: unknown key"),
        (["+experiment.colour=red"], "train", "experiment.colour: unknown key"),
        (["+bound.speed=1"], "bound", "bound.speed: unknown key"),
        (["train.resume=maybe"], "train", "train.resume='maybe': expected true or false"),
        (["eval.deterministic=maybe"], "evaluate", "eval.deterministic='maybe': expected true or false"),
        (["train.episodes=3"], "train", "train.episodes=3: episodes run in rounds of train.envs=4"),
        (["train.checkpoint_every=0"], "train", "train.checkpoint_every=0: must be a positive count"),
        (
            ["train.reuse_from=/no/such/archive"],
            "train",
            "train.reuse_from='/no/such/archive': no such folder",
        ),
        (
            ["algorithm.minibatch_slots=100"],
            "train",
            "algorithm.minibatch_slots=100: must divide time.n_slots",
        ),
        (["time.n_slots=100"], "train", "algorithm.minibatch_slots=72: must divide time.n_slots=100"),
        (["algorithm.rmsprop_alpha=2"], "train", "algorithm.rmsprop_alpha=2.0: must lie in [0, 1)"),
        (["algorithm.rmsprop_eps=-1"], "train", "algorithm.rmsprop_eps=-1.0: must be > 0"),
        (["algorithm.max_grad_norm=-1"], "train", "algorithm.max_grad_norm=-1.0: must be > 0"),
        (["algorithm.entropy_coef=-0.1"], "train", "algorithm.entropy_coef=-0.1: must be >= 0"),
        (["algorithm.gamma=1.5"], "train", "algorithm.gamma=1.5: must lie in [0, 1)"),
        (
            ["algorithm.hidden_width=0"],
            "train",
            "algorithm.hidden_width=0: a layer width must lie in [1, 4096]",
        ),
        (
            ["algorithm.branch_width=300000"],
            "train",
            "algorithm.branch_width=300000: a layer width must lie in",
        ),
        (
            ["algorithm.actor_lr=1e9"],
            "train",
            "algorithm.actor_lr=1000000000.0: a learning rate must lie in (0, 1]",
        ),
        (["seed=99999999999999999999999"], "train", "must lie in [0, 2**32)"),
        (
            ["eval.seed=18446744073709551616"],
            "evaluate",
            "eval.seed=18446744073709551616: must lie in [0, 2**32)",
        ),
        (["device=cpu:7"], "evaluate", "device='cpu:7': the CPU is cpu (or cpu:0)"),
        (["bound.mip_rel_gap=2"], "bound", "bound.mip_rel_gap=2.0: must lie in [0, 1)"),
        (["eval.out=results.txt"], "evaluate", "eval.out='results.txt': a JSON file"),
        (
            ["algorithm=ncms", "checkpoint=x.pt"],
            "evaluate",
            "algorithm=ncms is rule-based and uses no checkpoint",
        ),
        (["time.epoch_utc=1850-01-01T00:00:00Z"], "train", "must lie in the years 1950-2100"),
        (["time.slot_s=1e-9"], "train", "time.slot_s=1e-09: must lie in [1, 86400] s"),
        (["time.n_slots=30000000"], "train", "time.n_slots=30000000: must be a count in [1, 100000]"),
        (
            ["scenario.domains.D1.constellation.altitude_km=1e7"],
            "train",
            "altitude_km=10000000.0: must lie in",
        ),
        (["links.ebn0_required_db=-500"], "train", "must be >= -1.59 dB (the Shannon limit)"),
        (["algorithm=ncms"], "train", "algorithm='ncms': is rule-based: there is nothing to train"),
        (
            ["algorithm=ncms", "env.action_structure=hierarchical"],
            "evaluate",
            "env.action_structure='hierarchical': algorithm=ncms runs the 'direct' structure",
        ),
        (["algorithm.kind=rule"], "train", "algorithm.kind='rule': algorithm=hicms is 'learned'"),
        (["algorithm=bts", "algorithm.rule=first_feasible"], "evaluate", "algorithm.rule='first_feasible'"),
        (["eval.episodes=0"], "evaluate", "eval.episodes=0: must be a positive count"),
        (["eval.allow_changed=[scenario]"], "evaluate", "eval.allow_changed='scenario': one of"),
        (["logger=wandb", "logger.mode=sometimes"], "train", "logger.mode='sometimes': must be one of"),
        (
            ["algorithm=hicms"],
            "evaluate",
            "checkpoint=None: algorithm=hicms is learned: give checkpoint=PATH",
        ),
        (["bound.method=guess"], "bound", "bound.method='guess': must be one of"),
        (
            ["resources.harvest_power_w=inf"],
            "train",
            "resources.harvest_power_w=inf: expected a finite number",
        ),
        (["links.margin_db=-3"], "train", "links.margin_db=-3.0: a link margin must be >= 0 dB"),
        (["sgl.propagation_loss_db=-1"], "train", "sgl.propagation_loss_db=-1.0: a loss must be >= 0 dB"),
    ],
)
def test_every_bad_value_is_named_before_any_work(overrides, entry, message):
    with pytest.raises(ConfigError) as info:
        check_run(compose(overrides), entry)
    assert message in str(info.value)


def test_the_shipped_configurations_pass_the_checks():
    for overrides in ([], ["algorithm=icms", "mode=burst"], ["algorithm=idms", "scenario=k6"]):
        check_run(compose(overrides), "train")
    for overrides in (["algorithm=ncms"], ["algorithm=bts"], ["algorithm=cgr", "scenario=k4_gps_tle"]):
        check_run(compose(overrides), "evaluate")


@pytest.mark.parametrize(
    ("key", "kind"),
    [("train.out_dir", "file"), ("eval.out", "folder"), ("eval.out", "below a file")],
)
def test_output_paths_are_checked_before_the_training(tmp_path, small_plan, key, kind, monkeypatch):
    a_file = tmp_path / "a_file"
    a_file.write_text("not a folder")
    value = {"file": a_file, "folder": tmp_path, "below a file": a_file / "eval.json"}[kind]
    overrides = [*SMALL, "train.episodes=2", f"train.out_dir={tmp_path / 'run'}", f"{key}={value}"]
    monkeypatch.setattr("hicms.experiment.train.env_for", _no_work)
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        train(compose(overrides), plan=small_plan)


def _no_work(*args, **kwargs):
    raise AssertionError("work started before the output path was checked")


# ------------------------------------------------------------------------------------------- entry points
def run_module(module: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run(
        [sys.executable, "-m", module, *args],
        cwd=cwd,
        env={**env, "PYTHONPATH": str(REPO), "WANDB_MODE": "offline"},
        capture_output=True,
        text=True,
        timeout=300,
    )


def assert_named(proc: subprocess.CompletedProcess, *names: str) -> None:
    assert proc.returncode != 0, proc.stdout
    assert "Traceback" not in proc.stderr, proc.stderr
    for name in names:
        assert name in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) <= 6, proc.stderr


QUICK = ["scenario=k2", "time.n_slots=6", "eval.episodes=1", "++algorithm.minibatch_slots=6", "train.envs=1"]


@pytest.mark.parametrize(
    ("module", "args", "names"),
    [
        ("hicms.train", [*QUICK, "train.episodes=1", "train.out_dir=a_file"], ["train.out_dir=", "a_file"]),
        ("hicms.train", [*QUICK, "algorithm.rmsprop_alpha=2"], ["algorithm.rmsprop_alpha=2.0"]),
        ("hicms.evaluate", [*QUICK, "algorithm=ncms", "eval.out=a_dir.json"], ["eval.out='", "is a folder"]),
        ("hicms.evaluate", [*QUICK, "algorithm=ncms", "device=tpu"], ["device='tpu'"]),
        (
            "hicms.evaluate",
            [*QUICK, "algorithm=hicms", "checkpoint=missing.pt"],
            ["missing.pt", "no such file"],
        ),
        (
            "hicms.evaluate",
            [*QUICK, "algorithm=hicms", "checkpoint=a_dir.json"],
            ["checkpoint='", "a_dir.json': a folder, not a checkpoint file", "checkpoint.pt'"],
        ),
        ("hicms.diagnose", [*QUICK, "algorithm=bts", "eval.deterministic=maybe"], ["eval.deterministic="]),
        (
            "hicms.evaluate",
            [*QUICK, "algorithm=ncms", "eval.allow_changed=[faults"],
            ["error: override 'eval.allow_changed=[faults': no viable alternative at input '[faults'"],
        ),
        ("hicms.bound", [*QUICK, "bound.out=a_file/bound.json"], ["bound.out=", "a_file"]),
        ("hicms.evaluate", [*QUICK, "algorithm=ncms", "hydra.run.dir=a_file/run"], ["hydra.run.dir="]),
        (
            "hicms.experiment",
            ["+experiment=sgl_rate", *QUICK, "algorithm=ncms", "sgl.fixed_rate_mbps=20", "seed=0", "seed=-1"],
            ["seed=-1"],
        ),
    ],
)
def test_entry_points_print_the_named_error_without_a_traceback(tmp_path, module, args, names):
    (tmp_path / "a_file").write_text("not a folder")
    (tmp_path / "a_dir.json").mkdir()
    proc = run_module(module, *args, cwd=tmp_path)
    assert_named(proc, *names)


def test_the_debug_switch_shows_the_traceback(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(REPO), "HYDRA_FULL_ERROR": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "hicms.evaluate", *QUICK, "algorithm=ncms", "device=tpu"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode != 0
    assert "Traceback" in proc.stderr and "device='tpu'" in proc.stderr


def test_the_report_names_an_unreadable_result_and_an_unusable_out(tmp_path, capsys):
    from hicms.report import main as report_main

    job = tmp_path / "runs" / "sweep" / "0"
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "overrides.yaml").write_text("- +experiment=sgl_rate\n- algorithm=ncms\n")
    (job / "result.json").write_bytes(b"\x80\x81\xff binary")
    (tmp_path / "a_file").write_text("")
    assert report_main([str(tmp_path / "runs"), "--out", str(tmp_path / "a_file")]) == 2
    assert "--out=" in capsys.readouterr().err
    assert report_main([str(tmp_path / "runs"), "--out", str(tmp_path / "report"), "--check"]) == 1
    assert str(job / "result.json") in capsys.readouterr().out
    assert report_main([str(tmp_path / "nowhere")]) == 2
    assert "RUNS_DIR=" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------- checkpoints
@pytest.fixture(scope="module")
def trained(tmp_path_factory, small_plan):
    """A finished two-episode HICMS run (seed 0, Mode 1)."""
    folder = tmp_path_factory.mktemp("trained")
    train(compose([*SMALL, "train.episodes=2", f"train.out_dir={folder}"]), plan=small_plan)
    return folder


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (["seed=1"], "seed=0 there, seed=1 here"),
        (["algorithm.actor_lr=0.001"], "algorithm.actor_lr=0.00025 there, algorithm.actor_lr=0.001 here"),
        (["mode=burst"], "mode."),
        (["resources.cs_battery_kj=50"], "resources.cs_battery_kj=200.0 there"),
    ],
)
def test_no_run_resumes_another_runs_checkpoint(tmp_path, trained, small_plan, change, named):
    import shutil

    folder = tmp_path / "copy"
    shutil.copytree(trained, folder)
    cfg = compose([*SMALL, "train.episodes=4", "train.resume=true", f"train.out_dir={folder}", *change])
    with pytest.raises(CheckpointError) as info:
        train(cfg, plan=small_plan)
    assert "holds another run's checkpoint" in str(info.value) and named in str(info.value)


def test_a_fresh_run_refuses_a_folder_holding_a_checkpoint(trained, small_plan):
    cfg = compose([*SMALL, "train.episodes=2", f"train.out_dir={trained}"])
    with pytest.raises(CheckpointError, match="holds the checkpoint of an earlier run"):
        train(cfg, plan=small_plan)


def test_evaluation_refuses_another_configuration_unless_allowed(trained, small_plan):
    ckpt = trained / "checkpoint.pt"
    burst = [*SMALL, "mode=burst", f"checkpoint={ckpt}"]
    with pytest.raises(CheckpointError) as info:
        evaluate(compose(burst), plan=small_plan)
    assert "mode." in str(info.value) and "eval.allow_changed=[mode]" in str(info.value)
    with pytest.raises(CheckpointError, match="seed=0 there, seed=1 here"):
        evaluate(compose([*SMALL, "seed=1", f"checkpoint={ckpt}"]), plan=small_plan)
    result = evaluate(compose([*burst, "eval.allow_changed=[mode]"]), plan=small_plan)
    assert result["changed_from_training"]["mode.name"] == ["common", "burst"]
    assert result["checkpoint"] == str(ckpt) and result["trained_episodes"] == 2
    same = evaluate(compose([*SMALL, f"checkpoint={ckpt}", "eval.episodes=2"]), plan=small_plan)
    assert "changed_from_training" not in same


def test_a_fault_free_policy_is_evaluated_under_faults_only_when_allowed(trained, small_plan):
    ckpt = trained / "checkpoint.pt"
    faulty = [*SMALL, "faults=heavy", f"checkpoint={ckpt}", "eval.episodes=1"]
    with pytest.raises(CheckpointError) as info:
        evaluate(compose(faulty), plan=small_plan)
    assert "faults." in str(info.value) and "eval.allow_changed=[faults]" in str(info.value)
    result = evaluate(compose([*faulty, "eval.allow_changed=[faults]"]), plan=small_plan)
    assert result["changed_from_training"]["faults.name"] == ["none", "heavy"]
    inactive = evaluate(
        compose([*SMALL, "faults=heavy", "faults.intensity=0", f"checkpoint={ckpt}"]), plan=small_plan
    )
    assert "changed_from_training" not in inactive  # no fault can happen: the network it was trained on


def test_a_checkpoint_from_before_a_key_existed_resumes(tmp_path, trained, small_plan):
    """A checkpoint recorded before ``faults`` and the bound's options existed lacks their keys: at the
    behaviour from before (no faults, no early stop) the run resumes; faults that can happen are another run."""
    import shutil

    folder = tmp_path / "copy"
    shutil.copytree(trained, folder)
    payload = torch.load(folder / "checkpoint.pt", weights_only=True)
    identity = payload["meta"]["identity"]
    assert any(k.startswith("faults.") for k in identity)
    payload["meta"]["identity"] = {k: v for k, v in identity.items() if not k.startswith("faults.")}
    torch.save(payload, folder / "checkpoint.pt")
    resume = [*SMALL, "train.resume=true", f"train.out_dir={folder}"]
    with pytest.raises(CheckpointError, match="faults[.][a-z_.]+='<absent>' there"):
        train(compose([*resume, "train.episodes=4", "faults=light"]), plan=small_plan)
    summary = train(compose([*resume, "train.episodes=4"]), plan=small_plan)
    assert len(summary["history"]) == 4


def test_a_checkpoint_without_a_run_identity_is_refused(tmp_path, trained, small_plan):
    payload = torch.load(trained / "checkpoint.pt", weights_only=True)
    del payload["meta"]["identity"]
    old = tmp_path / "old.pt"
    torch.save(payload, old)
    with pytest.raises(CheckpointError, match="did not record its run's identity"):
        evaluate(compose([*SMALL, f"checkpoint={old}"]), plan=small_plan)


def test_a_changed_tle_file_is_another_run(tmp_path):
    from hicms.checkpoint import differences, run_identity

    tle = (REPO / "hicms" / "data" / "tle" / "gps.tle").read_text()
    copy = tmp_path / "gps.tle"
    copy.write_text(tle)
    key = "scenario.domains.D4.constellation.tle_file"
    before = run_identity(compose(["scenario=k4_gps_tle", "scenario.name=gps_copy", f"{key}={copy}"]))
    copy.write_text(tle.replace("GPS", "GPs", 1))
    after = run_identity(compose(["scenario=k4_gps_tle", "scenario.name=gps_copy", f"{key}={copy}"]))
    assert [d[0] for d in differences(before, after)] == [f"{key}:sha256"]
    # a byte-identical copy elsewhere is the same input
    elsewhere = tmp_path / "other" / "gps.tle"
    elsewhere.parent.mkdir()
    elsewhere.write_text(copy.read_text())
    assert (
        differences(
            after,
            run_identity(compose(["scenario=k4_gps_tle", "scenario.name=gps_copy", f"{key}={elsewhere}"])),
        )
        == []
    )


# ------------------------------------------------------------------------------------------ crash consistency
def scalar_files(folder: Path) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): p.read_text() for p in sorted((folder / "logs").rglob("*.csv"))}


def test_an_interrupted_run_resumes_with_each_log_step_once(tmp_path, small_plan, monkeypatch):
    straight = tmp_path / "straight"
    train(compose([*SMALL, "train.episodes=6", f"train.out_dir={straight}"]), plan=small_plan)

    cut = tmp_path / "cut"
    import hicms.experiment.train as train_module

    real_save, calls = train_module.save_checkpoint, []

    def killed_on_the_second_checkpoint(payload, path):
        calls.append(path)
        if len(calls) == 2:  # logs of round 2 are written, its checkpoint is not
            Path(path).with_name(f".{Path(path).name}.tmp-99999").write_bytes(b"half")
            raise KeyboardInterrupt
        real_save(payload, path)

    monkeypatch.setattr(train_module, "save_checkpoint", killed_on_the_second_checkpoint)
    with pytest.raises(KeyboardInterrupt):
        train(compose([*SMALL, "train.episodes=6", f"train.out_dir={cut}"]), plan=small_plan)
    monkeypatch.setattr(train_module, "save_checkpoint", real_save)
    assert (cut / ".checkpoint.pt.tmp-99999").exists()
    train(compose([*SMALL, "train.episodes=6", "train.resume=true", f"train.out_dir={cut}"]), plan=small_plan)
    assert not list(cut.glob(".*.tmp-*"))
    assert scalar_files(cut) == scalar_files(straight)
    rows = scalar_files(cut)
    mcr = next(text for name, text in rows.items() if name.endswith("train/episode/mcr.csv"))
    assert [int(line.split(",")[0]) for line in mcr.splitlines()] == list(range(6))


def test_a_checkpoint_is_written_at_the_end_whatever_the_cadence(tmp_path, small_plan):
    cfg = compose([*SMALL, "train.episodes=4", "train.checkpoint_every=100", f"train.out_dir={tmp_path}"])
    train(cfg, plan=small_plan)
    payload = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert payload["progress"]["rounds"] == 2 and len(payload["history"]) == 4


def test_a_failed_evaluation_leaves_no_older_result(tmp_path, small_plan, monkeypatch):
    out = tmp_path / "eval.json"
    write_json({"algorithm": "ncms", "stale": True}, out)

    def fails(*args, **kwargs):
        raise RuntimeError("the evaluation died")

    monkeypatch.setattr("hicms.experiment.evaluate.run_episodes", fails)
    with pytest.raises(RuntimeError):
        evaluate(compose([*SMALL[:2], "algorithm=ncms", f"eval.out={out}"]), plan=small_plan)
    assert not out.exists()


def test_a_training_removes_the_results_it_will_replace(tmp_path, small_plan, monkeypatch):
    for name in ("eval.json", "train_summary.json"):
        write_json({"stale": True}, tmp_path / name)

    def fails(*args, **kwargs):
        raise RuntimeError("the training died")

    monkeypatch.setattr("hicms.experiment.train.agent_for", fails)
    with pytest.raises(RuntimeError):
        train(compose([*SMALL, "train.episodes=2", f"train.out_dir={tmp_path}"]), plan=small_plan)
    assert not (tmp_path / "eval.json").exists() and not (tmp_path / "train_summary.json").exists()


def test_unreadable_archive_results_are_not_reused(tmp_path):
    from hicms.experiment import finished_result

    path = tmp_path / "result.json"
    path.write_bytes(b"\xff\xfe not json")
    assert finished_result(path, "any") is None


def test_a_resume_keeps_the_runs_logger(tmp_path, trained, small_plan):
    import shutil

    folder = tmp_path / "copy"
    shutil.copytree(trained, folder)
    cfg = compose(
        [*SMALL, "train.episodes=4", "train.resume=true", f"train.out_dir={folder}", "logger=tensorboard"]
    )
    with pytest.raises(CheckpointError, match="logged to csv; resume it with logger=csv"):
        train(cfg, plan=small_plan)


def test_a_diverged_update_is_named(small_plan):
    from hicms.algorithms import build_agent
    from hicms.algorithms.a2c import TrainingDiverged
    from hicms.env import make_env

    cfg = compose(SMALL)
    learner = next(iter(build_agent(cfg, make_env(cfg=cfg, plan=small_plan)).learner.learners.values()))
    logs = {"actor_loss": 0.5, "critic_loss": 0.25}
    learner._check_finite(logs)  # finite: nothing to say
    with torch.no_grad():
        next(learner.actor.parameters()).view(-1)[0] = float("nan")
    with pytest.raises(
        TrainingDiverged, match="training diverged: stage .* lower algorithm.actor_lr=0.00025"
    ):
        learner._check_finite(logs)


GOOD_RESULT = {
    "status": "ok",
    "experiment": "sgl_rate",
    "algorithm": "ncms",
    "seed": 0,
    "x": 60.0,
    "panel": None,
    "episodes": [
        {
            "generated": 10,
            "completed": 5,
            "completed_common": 5,
            "completed_burst": 0,
            "expired": 5,
            "dropped": 0,
            "mcr": 0.5,
        }
    ],
}


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"seed": "abc"}, "seed='abc': expected a int"),
        ({"seed": 1.5}, "seed=1.5: expected a int"),
        ({"seed": [0]}, "seed=[0]: expected a int"),
        ({"experiment": ["sgl_rate"]}, "experiment=['sgl_rate']: expected a str"),
        ({"spec": "oops"}, "spec='oops': expected a dict"),
        ({"x": {"a": 1}}, "x={'a': 1}: expected a number or a string"),
        ({"episodes": []}, "a finished job without its evaluation episodes"),
        ({"episodes": [{**GOOD_RESULT["episodes"][0], "mcr": 7.5}]}, "episodes[0].mcr=7.5: expected a rate"),
        (
            {"episodes": [{**GOOD_RESULT["episodes"][0], "completed": float("nan")}]},
            "episodes[0].completed=nan",
        ),
    ],
)
def test_the_report_refuses_a_result_of_the_wrong_shape(tmp_path, capsys, change, named):
    from hicms.report import main as report_main

    job = tmp_path / "runs" / "sweep" / "0"
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "overrides.yaml").write_text("- +experiment=sgl_rate\n- algorithm=ncms\n")
    (job / "result.json").write_text(json.dumps({**GOOD_RESULT, **change}))
    assert report_main([str(tmp_path / "runs"), "--out", str(tmp_path / "report"), "--check"]) == 1
    out = capsys.readouterr().out
    assert str(job / "result.json") in out and named in out


def test_a_tle_scenario_flies_at_its_tles_epoch_and_warns_of_or_refuses_stale_ones(caplog):
    gps = ["scenario=k4_gps_tle", "time.n_slots=2"]
    with caplog.at_level("INFO", logger="hicms.network.contact_plan"):
        plan = build_contact_plan(plan_config(compose(gps)))
    # the latest of the sample's element-set epochs (2025-11-21T20:17Z), floored to the minute
    assert plan.epoch.isoformat() == "2025-11-21T20:16:00+00:00"
    assert "slot 0 at the TLEs' epoch 2025-11-21T20:16:00" in caplog.text
    assert "days from its TLE epoch" not in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING", logger="hicms.network.contact_plan"):
        build_contact_plan(plan_config(compose([*gps, "scenario.epoch_utc=2026-01-15T00:00:00Z"])))
    assert "at epoch 2026-01-15T00:00:00Z: " in caplog.text
    assert "days from its TLE epoch, past stale_days=14" in caplog.text
    with pytest.raises(ConfigError, match=r"days from its TLE epoch: more than max_age_days=365"):
        build_contact_plan(plan_config(compose([*gps, "scenario.epoch_utc=2022-10-15T04:00:00Z"])))
    # time.epoch_utc is a Walker scenario's: set on a TLE scenario it is named, not ignored
    with pytest.raises(
        ConfigError, match=r"^time.epoch_utc='2025-01-01T00:00:00Z': a scenario that flies TLEs"
    ):
        build_contact_plan(plan_config(compose([*gps, "time.epoch_utc=2025-01-01T00:00:00Z"])))
