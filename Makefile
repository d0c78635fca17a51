# One-command set-up and test. `make test` works on a fresh machine: it creates .venv,
# installs the pinned Python dependencies (requirements.txt), builds the extension in release
# mode, then runs the Rust tests and the Python tests.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test venv build rust-test py-test lint bench clean demo system-deps

test: system-deps rust-test py-test

# Debian libraries for headless rendering (apt-get as root when missing).
system-deps:
	bash scripts/system-deps.sh

$(STAMP): requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	touch $(STAMP)

venv: $(STAMP)

ENVS_STAMP := $(VENV)/.envs-installed

build: $(STAMP) $(ENVS_STAMP)
	VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(VENV))/bin:$$PATH \
		$(VENV)/bin/maturin develop --release --quiet -m python/Cargo.toml

# The environments package, editable (no deps: wbc comes from maturin, the rest from requirements.txt).
$(ENVS_STAMP): $(STAMP) envs/pyproject.toml
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e envs
	touch $(ENVS_STAMP)

rust-test:
	cargo test --release -p wbc

# Headless rendering for the environment tests (EGL; .ci/run installs the system libraries).
py-test: build
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(PY) -m pytest -q tests

lint: venv
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: build
	cargo bench -p wbc

# The README's main command: set up, train SAC on wbc/PandaReach-v0 (the config's default
# budget: 8 min measured on the 2-core VM at load 2-4, longer on a busy machine), evaluate it and print the table. Everything lands in
# $(DEMO_OUT): model.zip, report.md, learning_curve.png, metrics.json. Running it again
# continues (or reuses) that run. DEMO_STEPS=N changes the budget.
DEMO_OUT ?= runs/demo
DEMO_STEPS ?=
DEMO_EPISODES ?= 50
demo: system-deps build
	$(PY) -m training.train $(if $(wildcard $(DEMO_OUT)/config.yaml),--resume,--env wbc/PandaReach-v0 --algo sac) \
		--out $(DEMO_OUT) $(if $(DEMO_STEPS),--steps $(DEMO_STEPS))
	$(PY) -m training.evaluate $(DEMO_OUT) --episodes $(DEMO_EPISODES)

clean:
	cargo clean
	rm -rf $(VENV)
