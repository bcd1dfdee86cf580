"""hicms.diagnose: action shares and IDL use, checked on rules whose behaviour is known exactly."""

from __future__ import annotations

import pytest

from hicms.config import ConfigError, compose
from hicms.experiment.diagnose import diagnose

SHORT = ["scenario=k3", "time.n_slots=12", "eval.episodes=2"]


def test_direct_only_never_uses_an_isl_or_idl():
    result = diagnose(compose([*SHORT, "algorithm=ncms"]))
    for shares in result["action_shares"].values():
        assert sum(shares.values()) == pytest.approx(1.0)
        assert shares["ISL"] == 0.0
        assert set(shares) == {"downlink", "ISL", "hold"}
    assert result["cs_idl_use_when_feasible"] is None  # the direct structure has no IDL


def test_uniform_random_takes_feasible_idls_and_never_infeasible_ones():
    result = diagnose(compose([*SHORT, "algorithm=bts"]))
    flat = result["action_shares"]["cs/flat"]
    assert sum(flat.values()) == pytest.approx(1.0)
    use = result["cs_idl_use_when_feasible"]
    # BTS draws uniformly over the feasible actions: with an IDL and at least one other action feasible, the
    # IDL share lies strictly between 0 and 1
    for row in use.values():
        assert row["decisions"] > 0
        assert 0.0 < row["idl_share"] < 1.0


def test_a_learned_algorithm_without_checkpoint_is_refused():
    with pytest.raises(ConfigError, match="checkpoint"):
        diagnose(compose([*SHORT, "algorithm=hicms"]))


def test_a_standalone_evaluation_repeats_its_sampled_actions():
    """BTS samples its actions: two standalone evaluations must still give the same episodes."""
    from hicms.experiment.evaluate import evaluate

    cfg = compose([*SHORT, "algorithm=bts"])
    first, second = evaluate(cfg), evaluate(cfg)
    assert first["episodes"] == second["episodes"]
    assert diagnose(cfg)["action_shares"] == diagnose(cfg)["action_shares"]


def test_every_evaluation_episode_counts_its_cs_idl_decisions():
    """The decisions with an IDL feasible are fixed by the plan (the same in every episode): per slot, the CSs
    with an IDL partner in reach, split by whether a station is in view; BTS takes some of them."""
    from hicms.env import structures
    from hicms.experiment.evaluate import evaluate, make_eval_env
    from hicms.run_config import check_run

    cfg = compose([*SHORT, "algorithm=bts"])
    env = make_eval_env(check_run(cfg, "evaluate"))
    feasible = env.tables.feasible[:, env.group_index["cs"]]  # [T, n_cs, L + 2]
    idl_ok = structures.idl_columns(feasible, env.n_aux).any(-1)
    expected = {
        "no_station_in_view": int((idl_ok & ~feasible[..., 0]).sum()),
        "station_in_view": int((idl_ok & feasible[..., 0]).sum()),
    }
    assert all(n > 0 for n in expected.values())
    episodes = evaluate(cfg)["episodes"]
    for episode in episodes:
        for view, n in expected.items():
            use = episode["cs_idl_use"][view]
            assert use["decisions"] == n
            assert 0 < use["idl"] < n
            assert use["idl_share"] == use["idl"] / n
    # diagnose sums the same counts over the episodes
    total = diagnose(cfg)["cs_idl_use_when_feasible"]["no_station_in_view"]
    assert total["decisions"] == len(episodes) * expected["no_station_in_view"]
    idl = sum(e["cs_idl_use"]["no_station_in_view"]["idl"] for e in episodes)
    assert total["idl_share"] == idl / total["decisions"]
    assert evaluate(compose([*SHORT, "algorithm=ncms"]))["episodes"][0]["cs_idl_use"] is None
