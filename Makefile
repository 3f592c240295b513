# One-command entry points.  Every target sets up on first use (tools/setup.sh
# is idempotent: a second run with nothing changed takes seconds).
SHELL := /bin/bash
ENV := source tools/env.sh >/dev/null &&
PYTEST_ARGS ?=

.PHONY: setup lint test test-loaded demo bench lock clean

setup:
	@tools/setup.sh

# ruff with the repository's ruff.toml: no findings allowed.
lint: setup
	@$(ENV) ruff check .

# Two pytest-xdist workers (the CI machine's 2 cores; the suite mostly waits on processes and DDS);
# the wall-clock tests share the group `realtime`, run one after the other by one worker; then the
# tests marked `solo` (the serial closed loop) alone.  Exit status 5 of the second run (nothing
# selected, when PYTEST_ARGS names other tests) is not a failure.  TEST_WORKERS=0: one process.
TEST_WORKERS ?= 2
test: lint
	@$(ENV) python -m pytest -n $(TEST_WORKERS) --dist loadgroup -m 'not solo' $(PYTEST_ARGS)
	@$(ENV) python -m pytest -m solo $(PYTEST_ARGS) || [ $$? -eq 5 ]

# The suite beside two CPU-bound processes (a busy CI machine); LOAD_PROCESSES=n for another count.
test-loaded: setup
	@PYTEST_ARGS="$(PYTEST_ARGS)" tools/test_loaded.sh

demo: setup
	@$(ENV) python tools/demo.py $(if $(LIVE),--live)

bench: setup
	@$(ENV) python tools/bench.py

# Re-resolve tools/requirements.in into the pinned lock (needs network).
lock:
	@rm -rf /tmp/tvc-lock-venv && python3 -m venv /tmp/tvc-lock-venv && \
	  /tmp/tvc-lock-venv/bin/pip install -q -r tools/requirements.in && \
	  /tmp/tvc-lock-venv/bin/pip freeze | python3 tools/freeze_lock.py > tools/requirements.lock && \
	  echo "tools/requirements.lock updated"

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log .venv/.tvc-stamps/build
