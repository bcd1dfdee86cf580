# One entry point per job. Every target creates and reuses .venv itself.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
# the extras the venv gets: dev (tests, lint); CI adds ray and slurm (the distributed launchers, whose tests
# make test skips with a reason where they are absent): make test EXTRAS=dev,ray,slurm. Ray is left out of
# the default because torchrl imports it whenever it is installed (about 2 s more for every process). One
# stamp per set of extras, so that naming other extras installs them into the existing venv
EXTRAS ?= dev
comma := ,
STAMP := $(VENV)/.installed-$(subst $(comma),-,$(EXTRAS))
# where pip finds torch's CPU build: here pip's own configuration names a folder that holds it; on a machine
# without one, TORCH_INDEX=https://download.pytorch.org/whl/cpu (PyPI's Linux wheel is the multi-GB CUDA build)
TORCH_INDEX ?=
export WANDB_MODE ?= offline
export PYTHONUNBUFFERED := 1

.PHONY: venv run test lint bench export train evaluate reproduce reproduce-status reproduce-quick clean

venv: $(STAMP)

# torch goes in first so that the dependency range is met by the CPU build on disk, not a CUDA download
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "torch==2.13.0" $(if $(TORCH_INDEX),--index-url $(TORCH_INDEX))
	$(PY) -m pip install -q -e ".[$(EXTRAS)]"
	touch $(STAMP)

run: $(STAMP)
	$(PY) -m hicms.run

test: $(STAMP)
	$(PY) -m ruff check hicms tests benchmarks
	$(PY) -m ruff format --check hicms tests benchmarks
	$(PY) -m pytest -q tests

lint: $(STAMP)
	$(PY) -m ruff check hicms tests benchmarks
	$(PY) -m ruff format --check hicms tests benchmarks

bench: $(STAMP)
	$(PY) benchmarks/bench_contact_plan.py
	$(PY) benchmarks/bench_scale.py
	$(PY) benchmarks/bench_env.py
	$(PY) benchmarks/train_profile.py
	$(PY) benchmarks/train_ab.py 49270e4 --pairs 2

export: $(STAMP)
	$(PY) -m hicms.export $(ARGS)

# The paper's evaluation: one Hydra multirun sweep per figure and table (conf/experiment/), then the report.
# LAUNCHER picks how sweep points run: by default JOBS joblib workers, one per core (each job trains on one
# torch thread); LAUNCHER= runs them one by one, and docs/experiments.md shows Ray and submitit for Slurm
EXPERIMENTS := convergence sgl_rate battery burst_rate burst_survival cm_count scalability
JOBS ?= $(shell nproc 2>/dev/null || echo 1)
LAUNCHER ?= hydra/launcher=joblib hydra.launcher.n_jobs=$(JOBS)
REPRODUCE_DIR ?= outputs/reproduce
QUICK_DIR ?= outputs/reproduce-quick
QUICK_LAUNCHER ?= $(LAUNCHER)
# reduced budget: 8 training episodes, 2 evaluation episodes per seed, 3 seeds, 3 x values per figure (low,
# paper default, high), every K and mode of the table; measured in docs/experiments.md
QUICK := train.episodes=8 eval.episodes=2 seed=0,1,2
QUICK_convergence :=
QUICK_sgl_rate := sgl.fixed_rate_mbps=20,60,120
QUICK_battery := 'resources=choice({ncs_battery_kj:25,cs_battery_kj:50},\
	{ncs_battery_kj:100,cs_battery_kj:200},{ncs_battery_kj:200,cs_battery_kj:400})'
QUICK_burst_rate := mode.burst.rate_per_sat_slot=0.05,0.2,0.5
QUICK_burst_survival := mode.burst.survival_slots=1,3,9
QUICK_cm_count := scenario.domains.D1.missions.common_total=5280,10560,21120
QUICK_scalability :=
QUICK_faults := faults.intensity=0,0.5,1
# beyond the paper, in the quick run too (its full budget: docs/experiments.md)
QUICK_EXPERIMENTS := $(EXPERIMENTS) faults

# the paper's budgets (500 training episodes, 5 evaluation episodes per seed, as docs/RESULTS.md); reruns
# resume each job's checkpoint; REUSE=docs/runs takes every archived result of the same configuration
# instead of running its job (docs/experiments.md); a failed sweep does not stop the others, and the target
# fails at the end when any run failed or is missing (the report names them)
REUSE ?=
REPRODUCE_ARGS := eval.episodes=5
reproduce: $(STAMP)
	@status=0; \
	$(foreach e,$(EXPERIMENTS),$(PY) -m hicms.experiment +experiment=$(e) $(REPRODUCE_ARGS) \
		hydra.sweep.dir=$(REPRODUCE_DIR)/$(e) train.resume=true $(if $(REUSE),train.reuse_from=$(abspath $(REUSE))) \
		$(LAUNCHER) || status=1;) \
	$(PY) -m hicms.report $(REPRODUCE_DIR) --out outputs/report --check || status=1; \
	exit $$status

# what make reproduce would still run against an archive (REUSE, default docs/runs), per experiment and algorithm
reproduce-status: $(STAMP)
	$(PY) -m hicms.report $(or $(REUSE),docs/runs) --pending $(EXPERIMENTS) $(addprefix --override=,$(REPRODUCE_ARGS))

# every figure and the table at a reduced budget, from scratch, into outputs/report-quick
reproduce-quick: $(STAMP)
	rm -rf $(QUICK_DIR)
	@status=0; \
	$(foreach e,$(QUICK_EXPERIMENTS),$(PY) -m hicms.experiment +experiment=$(e) \
		hydra.sweep.dir=$(QUICK_DIR)/$(e) $(QUICK) $(QUICK_$(e)) $(QUICK_LAUNCHER) || status=1;) \
	$(PY) -m hicms.report $(QUICK_DIR) --out outputs/report-quick --check || status=1; \
	exit $$status

clean:
	rm -rf outputs/* multirun .pytest_cache .ruff_cache
