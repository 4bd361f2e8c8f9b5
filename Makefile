# Two commands: `make demo` (the paper's scenario) and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
# The lock (constraints.txt) pins every package that make test installs; `make test LOCK=` takes today's newest.
LOCK   ?= constraints.txt
PIN    := $(if $(LOCK),-c $(LOCK))

.PHONY: demo test paper conditions study fair-study lab-rotor fit-coverage estimators bench bench-short bench-short-de bench-tasks optimizers lint mutants lock clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Reinstall only when the project's metadata changes.
$(VENV)/.installed: pyproject.toml $(LOCK) | $(BIN)/python
	$(BIN)/python -m pip install --quiet $(PIN) -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml $(LOCK) | $(BIN)/python
	$(BIN)/python -m pip install --quiet $(PIN) -e '.[test]'
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/smpid-mujoco simulate --scenario paper

$(VENV)/.installed-plots: pyproject.toml $(LOCK) | $(BIN)/python
	$(BIN)/python -m pip install --quiet $(PIN) -e '.[plots]'
	touch $@ $(VENV)/.installed

# The paper's figures, the baselines and the voltage-limited TRMS, regenerated into results/
paper: $(VENV)/.installed-plots
	$(BIN)/python scripts/reproduce_paper.py --out results

# The paper's law and the baselines under real-machine conditions, into results/ (tables and lab.png)
conditions: $(VENV)/.installed-plots
	$(BIN)/python scripts/conditions.py --out results

$(VENV)/.installed-study: pyproject.toml $(LOCK) | $(BIN)/python
	$(BIN)/python -m pip install --quiet $(PIN) -e '.[plots,batch,campaign]'
	touch $@ $(VENV)/.installed $(VENV)/.installed-plots

# The campaign study of docs/campaigns.md: the paper's law against two baselines, 3,000 runs each, into results/
# (both on the default engine: every run a lane of the compiled batch kernel, the batch extra); then every
# controller tuned alike (fair-study, ≈ 18 min) and lab-rotor (its tunings resumed from results/lab_rotor/)
study: $(VENV)/.installed-study
	$(BIN)/smpid-mujoco sweep campaigns/robustness.toml --out results/robustness
	$(BIN)/smpid-mujoco sweep campaigns/published_models.toml --out results/published_models
	mkdir -p results/study
	for c in robustness published_models; do cp results/$$c/summary.md results/study/$$c.md; \
		cp results/$$c/summary.png results/study/$$c.png; done
	$(BIN)/python scripts/study_facts.py --results results --out results/study/facts.md
	$(BIN)/python scripts/fair_study.py --out results/study/fair.md
	$(BIN)/python scripts/lab_rotor.py --out results/lab_rotor

# The robustness study with every controller tuned by smpid-mujoco tune, the same budget each, judged on
# held-out draws: results/study/fair.md
fair-study: $(VENV)/.installed-study
	$(BIN)/python scripts/fair_study.py --out results/study/fair.md

# lab-rotor: the PID and the paper's law each tuned with the same budget for the voltage-limited TRMS under the
# lab's sensors on the three models and +-20 % draws of the standard one (the controller believing the standard
# model's published values); the best is written to scenarios/lab_rotor.toml, judged on every model and plant
# and under +-20 % uncertainty: results/lab_rotor/ (≈ 17 min from scratch, seconds with tunings made by this code; a tuning of other code is re-tuned)
lab-rotor: $(VENV)/.installed-test
	$(BIN)/python scripts/lab_rotor.py --out results/lab_rotor

# The benchmark (docs/bench.md): every built-in controller that runs as lanes, tuned by one protocol on every
# task, three seeds, as shipped (3000 runs a tuning) — about 2.2 h on this 2-core machine: results/bench-full/
bench: $(VENV)/.installed-test
	$(BIN)/smpid-mujoco bench --out results/bench-full

# The benchmark that results/bench/ holds and the docs quote: the same protocol on a smaller budget (900 runs a
# tuning, two training draws per model, one MuJoCo draw per model) — 41.5 min here
bench-short: $(VENV)/.installed-test
	$(BIN)/smpid-mujoco bench --budget 900 --cases 2 --mujoco-cases 1 --out results/bench

# The same benchmark with scipy's differential evolution in place of CMA-ES (docs/bench.md, "The optimiser"):
# results/bench-de/ — 46.4 min here (measured, the machine busy)
bench-short-de: $(VENV)/.installed-test
	$(BIN)/smpid-mujoco bench --budget 900 --cases 2 --mujoco-cases 1 --optimizer differential-evolution \
		--out results/bench-de

# The optimiser comparison of docs/bench.md ("The optimiser"): differential evolution against CMA-ES on every task
# for three controllers, 1,500 runs a tuning, three seeds, each from no start — about 2 h here (estimated), printed
optimizers: $(VENV)/.installed-test
	$(BIN)/python scripts/optimizer_comparison.py --tasks steps,tracking,disturbance,slow-regulation \
		--controllers pid,smpid,super-twisting --budget 1500 --seeds 3

# The benchmark's tasks as campaign files (campaigns/bench/), written from smpid_mujoco/bench/tasks.py
bench-tasks: $(VENV)/.installed-test
	$(BIN)/python scripts/bench_tasks.py

# How often fit's 95 % intervals hold a known truth, both plants, ten noise seeds: results/fit_coverage.md

fit-coverage: $(VENV)/.installed-test
	$(BIN)/python scripts/fit_coverage.py --out results

# The rate estimators (filtered difference, Levant, Kalman, ESO) on the lab scenario, five noise seeds, and the
# grid the observers' defaults were chosen on: results/estimators.md
estimators: $(VENV)/.installed
	$(BIN)/python scripts/estimators.py --grid --out results/estimators.md

# Lint, the wheel installed into a fresh venv and run from an empty directory, then the suite on every core
# (pytest-xdist: the tests share no file, port or cache entry that two workers could fight over).
test: lint $(VENV)/.installed-test
	bash scripts/wheel_smoke.sh $(BIN)/python $(LOCK)
	$(BIN)/python -m pytest -n auto

lint: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# Break one line at a time in the modules that produce reported numbers; each break must turn the suite red
mutants: $(VENV)/.installed-test
	$(BIN)/python scripts/mutants.py

# Refresh the lock on purpose: the test extra resolved today in a fresh venv, frozen into constraints.txt
lock:
	rm -rf .lock-venv && $(PYTHON) -m venv .lock-venv
	.lock-venv/bin/python -m pip install --quiet --upgrade pip
	.lock-venv/bin/python -m pip install --quiet -e '.[test]'
	{ sed -n '1,3p' constraints.txt; .lock-venv/bin/python -m pip freeze --exclude-editable | grep -v '^-e'; } > constraints.new
	mv constraints.new constraints.txt && rm -rf .lock-venv

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
