# ccpp: the two commands a newcomer needs are `make demo` and `make test`.
SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
ENV := source $(ROOT)/scripts/env.sh
# Bound the whole test run from outside: a Fast DDS teardown deadlock holds the GIL, so only a
# KILL from outside ends it (shared/docs/ENVIRONMENT.md).
TEST_TIMEOUT ?= 1500
# Two pytest-xdist workers, one per core of the reference machine: most slow tests wait on
# real-time ROS loops, so two at once halve the run (conftest.py gives each worker its own ROS
# domains). TEST_WORKERS=0 runs the tests one by one in this process.
TEST_WORKERS ?= 2
XDIST := -n $(TEST_WORKERS) --dist worksteal

.PHONY: setup demo test test-fast lint bench clean

setup:
	@bash $(ROOT)/scripts/setup.sh

demo: setup
	@$(ENV) && bash $(ROOT)/scripts/demo.sh

bench: setup
	@$(ENV) && bash $(ROOT)/scripts/bench.sh

lint: setup
	@$(ENV) && cd $(ROOT) && flake8 && python -m mypy --no-error-summary && echo 'lint: clean (flake8, mypy)'

test: setup lint
	@$(ENV) && cd $(ROOT) && timeout -s KILL $(TEST_TIMEOUT) python -m pytest -q $(XDIST) $(PYTEST_ARGS)

# The tests marked slow (closed loops, whole benchmark runs; about two thirds of the time) left out.
test-fast: setup lint
	@$(ENV) && cd $(ROOT) && timeout -s KILL $(TEST_TIMEOUT) python -m pytest -q $(XDIST) -m 'not slow' $(PYTEST_ARGS)

clean:
	rm -rf $(ROOT)/ros2_ws/build $(ROOT)/ros2_ws/install $(ROOT)/ros2_ws/log
