# The front door. `make help` lists the targets.
SHELL := /bin/bash
.DEFAULT_GOAL := help

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# Python's bytecode cache on for everything make runs, even where the environment turns it off
# (PYTHONDONTWRITEBYTECODE): without it every test worker and every service process compiles the
# project's modules again, and pytest rewrites every test module's asserts again (about half of
# a unit worker's start-up).
unexport PYTHONDONTWRITEBYTECODE

.PHONY: help venv franka test-hw-sim lock-franka test soak test-hosts unit integration e2e lint types bench eval lock clean up down logs replay certs \
	shots shots-deps render pictures

help: ## List the targets
	@grep -hE '^[a-zA-Z_-]+:.*?## ' $(MAKEFILE_LIST) | \
		awk 'BEGIN {FS = ":.*?## "}; {printf "  \033[36m%-10s\033[0m %s\n", $$1, $$2}'

# The virtual environment is rebuilt whenever the lock or the project metadata is newer than it.
$(STAMP): requirements.lock pyproject.toml
	@echo "bootstrapping $(VENV) from requirements.lock"
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@$(BIN)/python -c 'import sys; assert sys.version_info[:2] == (3, 11), "Python 3.11 is required"'
	$(BIN)/pip install --quiet -r requirements.lock
	$(BIN)/pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(STAMP)

venv: $(STAMP) ## Create or refresh .venv (also done by every target that needs it)

# The optional group .[franka] (franky-control, franky-sim and MuJoCo, ~650 MB) on top of the lock,
# for BACKEND=franka and make test-hw-sim; requirements.lock's pins constrain what it brings.
FRANKA := $(VENV)/.franka
$(FRANKA): $(STAMP) requirements-franka.lock
	$(BIN)/pip install --quiet -r requirements-franka.lock -c requirements.lock
	@touch $(FRANKA)

franka: $(FRANKA) ## Install the optional Franka group (.[franka] from requirements-franka.lock) into .venv

# The engine's compiled kernels, into numba's disk cache (shared/engine/__pycache__) whenever their
# source changes: make up's engine then loads them in a second or two instead of compiling them.
KERNELS := $(VENV)/.kernels
$(KERNELS): $(STAMP) shared/jit.py shared/engine/fast.py shared/engine/band.py shared/engine/solve_fast.py shared/engine/solve_work.py shared/engine/near.py shared/perception/edge_kernel.py
	$(BIN)/python -m shared.engine.warm
	@touch $(KERNELS)

test: $(STAMP) lint types unit integration e2e ## Lint, type-check and run the three test levels

unit: $(STAMP) $(KERNELS) ## Unit tests: pure functions, cores and handlers; no sockets, no processes (< 30 s)
	$(BIN)/pytest tests/unit -n 2

integration: $(STAMP) $(KERNELS) ## Integration tests: real Zenoh on loopback, real SQLite, one service at a time (serial: on two workers, timing checks of the security and perception tests failed in CI)
	$(BIN)/pytest tests/integration

e2e: $(STAMP) $(KERNELS) ## End-to-end tests: the launched stack driven by pbd
	$(BIN)/pytest tests/e2e

# PBD_FUZZ_EXAMPLES: payloads per key of the property-based fuzzing (the default run uses fewer).
soak: $(STAMP) $(KERNELS) ## The long fault and flood runs (~11 min on an idle 2-core machine): kills, supervision, a crash loop, store crashes, 1 kHz scenes, fuzzing
	PBD_FUZZ_EXAMPLES=1000 $(BIN)/pytest -m soak -s

test-hw-sim: $(FRANKA) $(KERNELS) ## The franka backend against franky-sim (the libfranka protocol from MuJoCo) on loopback: contract, execution, teaching
	$(BIN)/pytest tests/hwsim

test-hosts: $(STAMP) ## Three hosts in network namespaces (root): TLS, a scene move executed, a pulled cable (PLAIN=1: plain TCP)
	$(if $(PLAIN),PBD_HOSTS_PLAIN=1) $(BIN)/pytest tests/hosts -s

lint: $(STAMP) ## ruff
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

types: $(STAMP) ## mypy (strict)
	$(BIN)/mypy

# Identities of `make up SECURE=1` (pbd secure init; docs/security.md). Not committed.
IDENTITIES := recordings/identities

up: $(STAMP) $(KERNELS) $(if $(filter franka,$(BACKEND)),$(FRANKA)) ## Start the services (deploy/services.yaml), record the run; MODE=simulate, VIEWER=host:port, RERUN=off, SECURE=1 (TLS, identities, access control), ARM=fr3|panda|ur5e|PATH.urdf, BACKEND=franka ROBOT_IP=IP (a Franka arm; REALTIME=0 for franky-sim)
	$(if $(SECURE),@test -f $(IDENTITIES)/ca.pem || $(BIN)/pbd secure init --dir $(IDENTITIES))
	$(BIN)/python -m services.launcher $(if $(MODE),--engine-mode $(MODE)) $(if $(VIEWER),--viewer $(VIEWER)) $(if $(SECURE),--identities $(IDENTITIES)) $(if $(BACKEND),--robot-backend $(BACKEND)) $(if $(ROBOT_IP),--robot-ip $(ROBOT_IP)) $(if $(ARM),--arm $(ARM)) $(if $(filter 0,$(REALTIME)),--no-realtime)

certs: $(STAMP) ## A local CA and one identity per service and the operator in recordings/identities (FORCE=1 replaces them)
	$(BIN)/pbd secure init --dir $(IDENTITIES) $(if $(FORCE),--force)

down: $(STAMP) ## Stop a `make up` running in the background (pid in recordings/launcher.pid)
	$(BIN)/python -m services.launcher --down

replay: $(STAMP) ## Open a recorded run in the Rerun viewer (RUN=<run-id>; default: the newest)
	@$(BIN)/python -m services.launcher.replay $(if $(RUN),--run $(RUN))

# The headless viewer renders through Vulkan: on a machine without a GPU, Mesa's software driver.
SHOTS_PACKAGES := mesa-vulkan-drivers chromium
shots-deps: ## Install what make shots and make render need (root, Debian: mesa-vulkan-drivers, chromium for the web viewer's check; < 1 min)
	@test "$$(id -u)" = 0 || { echo "shots-deps: run as root (apt-get install $(SHOTS_PACKAGES))"; exit 1; }
	DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $(SHOTS_PACKAGES) \
		|| { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $(SHOTS_PACKAGES); }

shots: $(STAMP) ## The views of a run as PNGs in recordings/<run-id>/shots/, no display needed (RUN=<run-id>; default: the newest)
	@$(BIN)/python -m services.launcher.shots $(if $(RUN),--run $(RUN))

render: $(STAMP) $(KERNELS) ## The rendering checks: make shots on two known runs, make up VIEWER=web in headless Chromium (~4 min)
	$(BIN)/pytest tests/render

pictures: $(STAMP) $(KERNELS) ## Re-make docs/images/ from a scripted run of the README (~4 min)
	docs/images/make_pictures.sh

logs: ## Follow the log of the running (or last) `make up` (recordings/up.log)
	@test -f recordings/up.log || { echo "no recordings/up.log: run make up first"; exit 1; }
	tail -n 100 -f recordings/up.log

bench: $(STAMP) ## Benchmarks: prints a table and writes recordings/bench/*.json
	$(BIN)/python -m bench

# The runs behind docs/evaluation.md (A-K there), into recordings/eval/<run>/.
EVAL := recordings/eval
# The parameter set with bending terms and reaches from the closest approach (docs/evaluation.md,
# "Reach and curvature"), chosen on users 1-5; runs L-Q.
CURVED := --kbend 1e5 --psi-from closest --kref 300 --psi-power 6
PBD := $(BIN)/pbd
eval: $(STAMP) ## Every run of docs/evaluation.md into recordings/eval/ (RAIL=DIR adds the RAIL runs; ~45 min)
	$(PBD) eval synthetic --per-series 20 --seed 0 --methods particles identity rigid laplacian -o $(EVAL)/A-synthetic-full
	$(PBD) eval synthetic --per-series 5 --seed 0 --methods dmp -o $(EVAL)/B-synthetic-dmp5
	$(PBD) eval synthetic --per-series 5 --seed 0 --methods particles identity rigid laplacian -o $(EVAL)/C-synthetic-5
	$(PBD) eval synthetic --per-series 2 --seed 0 --methods particles --engine-method simulate -o $(EVAL)/D-synthetic-simulate2
	$(PBD) eval experiment2 --record -o $(EVAL)/I-experiment2
	$(PBD) eval synthetic --per-series 5 --seed 1 --methods particles identity laplacian $(CURVED) -o $(EVAL)/N-curved-synthetic-seed1
	$(PBD) eval synthetic --per-series 5 --seed 0 --methods particles $(CURVED) -o $(EVAL)/O-curved-synthetic-seed0
ifdef RAIL
	$(PBD) eval rail --data $(RAIL) --task REACHING --within-user -o $(EVAL)/E-rail-reaching
	$(PBD) eval rail --data $(RAIL) --task PUSHING --within-user -o $(EVAL)/F-rail-pushing
	$(PBD) eval rail --data $(RAIL) --task REACHING --within-user --across-groups -o $(EVAL)/G-target-reaching
	$(PBD) eval rail --data $(RAIL) --task PUSHING --within-user --across-groups -o $(EVAL)/H-target-pushing
	$(PBD) eval rail --data $(RAIL) --task REACHING --methods particles identity rigid laplacian -o $(EVAL)/J-rail-reaching-all-users
	$(PBD) eval rail --data $(RAIL) --task PUSHING --methods particles identity rigid laplacian -o $(EVAL)/K-rail-pushing-all-users
	$(PBD) eval rail --data $(RAIL) --task PUSHING --within-user --across-groups --methods dmp -o $(EVAL)/H-dmp-pushing
	$(PBD) eval rail --data $(RAIL) --task REACHING --within-user --across-groups --methods particles identity laplacian $(CURVED) --worst 3 -o $(EVAL)/L-curved-reaching
	$(PBD) eval rail --data $(RAIL) --task PUSHING --within-user --across-groups --methods particles identity laplacian $(CURVED) --worst 3 -o $(EVAL)/M-curved-pushing
	for task in REACHING PUSHING; do for half in "1 2 3 4 5" "6 7 8 9 10"; do \
		$(PBD) eval rail --data $(RAIL) --task $$task --within-user --across-groups --users $$half \
			--methods particles dmp $(CURVED) -o $(EVAL)/R-curved-$$task-users-$${half// /-}; done; done
	$(PBD) eval rail --data $(RAIL) --task REACHING --methods particles $(CURVED) -o $(EVAL)/P-curved-reaching-all-users
	$(PBD) eval rail --data $(RAIL) --task PUSHING --methods particles $(CURVED) -o $(EVAL)/Q-curved-pushing-all-users
else
	@echo "RAIL runs skipped: make eval RAIL=path/to/rail (the folder holding REACHING/ and PUSHING/)"
endif

lock: ## Re-resolve requirements.lock from pyproject.toml (needs the package index)
	rm -rf /tmp/pbd-lock && $(PYTHON) -m venv /tmp/pbd-lock
	/tmp/pbd-lock/bin/pip install --quiet -e '.[dev]'
	( echo '# Full transitive lock of runtime and development dependencies (Python 3.11, Linux x86_64).'; \
	  echo '# Regenerate with `make lock` after changing pyproject.toml.'; \
	  /tmp/pbd-lock/bin/pip freeze --exclude-editable; \
	  echo '# build tools for the editable install of the project itself'; \
	  echo 'setuptools==80.9.0'; echo 'wheel==0.45.1' ) > requirements.lock

lock-franka: ## Re-resolve requirements-franka.lock from pyproject.toml's franka group (needs the package index)
	rm -rf /tmp/pbd-lock-franka && $(PYTHON) -m venv /tmp/pbd-lock-franka
	/tmp/pbd-lock-franka/bin/pip install --quiet -r requirements.lock -e '.[franka]'
	( echo '# The optional group `.[franka]` (pyproject.toml): what it adds on top of requirements.lock'; \
	  echo '# (Python 3.11, Linux x86_64). `make franka` installs it into .venv; `make lock-franka` re-resolves it.'; \
	  /tmp/pbd-lock-franka/bin/pip freeze --exclude-editable | $(PYTHON) -c 'import sys; base = {l.split("==")[0].lower() for l in open("requirements.lock") if "==" in l}; sys.stdout.writelines(l for l in sys.stdin if l.split("==")[0].lower() not in base)' \
	  ) > requirements-franka.lock

clean: ## Remove .venv and caches
	rm -rf $(VENV) .mypy_cache .pytest_cache .ruff_cache
