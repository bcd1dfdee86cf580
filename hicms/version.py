"""Versions that outputs record: the package's, and the results version that job identities carry."""

__version__ = "0.1.0"

# Bump whenever a change of the code alters any job's result (the env's semantics, training, evaluation):
# results recorded under another version are never reused (``hicms.experiment.job_identity``), and no
# checkpoint of another version is resumed or evaluated (``hicms.checkpoint.run_identity``).
RESULTS_VERSION = 1
