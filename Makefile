# h2r: `make demo` sets everything up and runs the main job; `make test` sets up and runs the tests.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.h2r-installed
UV     := $(BIN)/uv
export MUJOCO_GL ?= egl

.PHONY: setup browser demo lint test test-all bench lock clean

$(STAMP): pyproject.toml requirements.lock
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check uv==0.13.8
	$(UV) pip sync --python $(BIN)/python requirements.lock
	$(UV) pip install --python $(BIN)/python --no-deps --editable .
	touch $(STAMP)

setup: $(STAMP)

# Headless Chromium and its driver for the HTML leaderboard's browser test (Debian's packages).
browser:
	@if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then \
		if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
			echo "installing chromium and chromium-driver (apt-get)"; \
			DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1 \
			|| { apt-get update -qq >/dev/null 2>&1 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1; } \
			|| echo "could not install chromium; the browser test will say so"; \
		else echo "chromium not found and apt-get unavailable: the browser test will say so"; fi; \
	fi

# The main job on the embedded default: build the sim-mae-tiny encoder once (MAE on expert-demo
# frames), then expert demos on the three CortexBench tasks, features from sim-mae-tiny and the
# random-init ViT-tiny, BC, seeded evaluation, results/runs/*.json and results/LEADERBOARD.md.
demo: setup
	$(BIN)/h2r-eval pretrain --preset sim-mae-tiny
	$(BIN)/h2r-eval --encoder sim-mae-tiny,random-vit-tiny --suite cortexbench --policy bc --preset quick

# ruff over every Python file and mypy over the packages (both pinned in requirements.lock, configured
# in pyproject.toml); make test runs it first and stops on a finding.
lint: setup
	$(BIN)/ruff check .
	$(BIN)/mypy encoders h2r_base h2r_envs h2r_eval

# Two pytest-xdist workers (TEST_WORKERS=0: serially); tests/conftest.py gives each one torch thread.
TEST_WORKERS ?= 2

test: setup browser lint
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS)

test-all: setup browser
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) -m "slow or not slow"

bench: setup
	cd bench && ../$(BIN)/python render.py && ../$(BIN)/python overhead.py && ../$(BIN)/python features.py \
		&& ../$(BIN)/python train.py && ../$(BIN)/python rollout.py && ../$(BIN)/python scaling.py

# Re-resolve the pinned stack into requirements.lock (hashes included).
lock:
	$(UV) pip compile pyproject.toml --python-version 3.11 --generate-hashes -o requirements.lock

clean:
	rm -rf $(VENV)
