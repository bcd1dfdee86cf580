"""hicms.diagnose: action shares and IDL use, checked on rules whose behaviour is known exactly."""

from __future__ import annotations

import pytest

from hicms.config import ConfigError, compose
from hicms.diagnose import diagnose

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
    from hicms.evaluate import evaluate

    cfg = compose([*SHORT, "algorithm=bts"])
    first, second = evaluate(cfg), evaluate(cfg)
    assert first["episodes"] == second["episodes"]
    assert diagnose(cfg)["action_shares"] == diagnose(cfg)["action_shares"]
