"""Versions that outputs record: the package's, the results version that job identities carry, and the git
commit of the code that ran."""

import subprocess
from pathlib import Path

__version__ = "0.1.0"

# Bump whenever a change of the code alters any job's result (the env's semantics, training, evaluation):
# results recorded under another version are never reused (``hicms.experiment.job_identity``), and no
# checkpoint of another version is resumed or evaluated (``hicms.checkpoint.run_identity``).
RESULTS_VERSION = 1

# configuration keys added after results were archived, with the value that reproduces the earlier
# behaviour: at that value a key is left out of a job's identity (``hicms.experiment.job_identity``), so
# archived jobs keep theirs (and are reused) and a job that sets it otherwise is a new job; a checkpoint's
# identity is compared without them likewise (``hicms.checkpoint.differences``), so a run resumes across the
# key's addition. An inactive ``faults`` section is treated the same way (the fault-free network).
IDENTITY_DEFAULTS = {
    "ground.stations": [],
    "scenario.epoch_utc": None,
    "mode.burst.rate_on_top": False,
    "eval.allow_changed": [],
    "env.relay_credit": "unconditional",
    "env.tms_aux_when": "always",
    "env.observation": "paper",
    "algorithm.advantage": "td0",
    "algorithm.gae_lambda": 0.95,
    "algorithm.normalize_advantage": False,
    "algorithm.imitate": "none",
    "algorithm.imitation_episodes": 0,
    "algorithm.imitation_epochs": 1,
    "algorithm.kickstart_coef": 0.0,
    "algorithm.kickstart_decay_episodes": 0,
}


# the keys of a domain's constellation that conf/domain_base/domain.yaml writes out and that the shipped domain
# files of a Walker pattern and of a TLE file left to the code before it, at the code's values then: dropped
# from identities at those values (``hicms.config.without_unchanging``), so that every identity a result
# recorded stays its identity.
LEFT_TO_THE_CODE = {
    "walker": {
        **{"raan_spread_deg": None, "raan_offset_deg": 0.0, "eccentricity": 0.0, "arg_perigee_deg": 0.0},
        **{"tle_file": None, "shell_tolerance_km": 10.0, "shell_tolerance_deg": 3.0},
        **{"stale_days": 14.0, "max_age_days": 365.0},
    },
    "tle": {
        **{"altitude_km": 0.0, "inclination_deg": 0.0, "phasing": 0},
        **{"raan_spread_deg": None, "raan_offset_deg": 0.0, "eccentricity": 0.0, "arg_perigee_deg": 0.0},
    },
}


def code_commit() -> str | None:
    """The git commit of the code that runs, marked when its working tree has changes; None outside a git
    checkout. Recorded in every result, so a report of archived runs can name the code that made them."""
    repo = Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=repo,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return f"{head} (with uncommitted changes)" if dirty else head


_RUNNING_CODE: list[str | None] = []


def running_code() -> str | None:
    """The commit of the code this process runs: ``code_commit()`` when it first asks, not at each job (a
    sweep's process keeps the modules it imported while the checkout moves on)."""
    if not _RUNNING_CODE:
        _RUNNING_CODE.append(code_commit())
    return _RUNNING_CODE[0]
