# One-command set-up on a fresh Debian 12 machine, idempotent: a second call takes seconds.
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
VULKAN := $(VENV)/.vulkan-ok
METHOD ?= gem
# test workers (pytest-xdist): auto = one per core; TEST_WORKERS=0 runs the tests in one process
TEST_WORKERS ?= auto
# the run `make bench` times with benchmarks/suite_cost.py (episodes against their PhysX time)
SUITE_COST ?= --suite goals --method gem --epochs 2

.PHONY: setup test run lint bench constraints clean

setup: $(STAMP) $(VULKAN)

$(VENV)/bin/python:
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

# torch first, pinned to the CPU wheel on disk, so the package's torch range is already met;
# then the package (editable) with every extra the tests need, at the tested versions
$(STAMP): pyproject.toml setup.py constraints.txt | $(VENV)/bin/python
	$(PY) -m pip install -q -c constraints.txt torch==2.13.0
	$(PY) -m pip install -q -c constraints.txt -e '.[dev,all]'
	touch $@

$(VULKAN): $(STAMP) .ci/setup_vulkan.sh
	bash .ci/setup_vulkan.sh $(PY)
	touch $@

# a test file runs in one worker (its module fixtures, such as shared scenes, built once);
# the slowest tests are listed at the end
test: setup
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile --durations=15

run: setup
	$(PY) -m llftc_bench.run --method $(METHOD)

# ruff, then the layering contracts of pyproject.toml ([tool.importlinter])
lint: setup
	$(VENV)/bin/ruff check llftc_bench tests benchmarks
	$(VENV)/bin/lint-imports --no-logo

bench: setup
	$(PY) benchmarks/actions.py
	$(PY) benchmarks/suite_cost.py $(SUITE_COST)

# after a change of the tested set: rewrite constraints.txt from this venv (then run the tests)
constraints: setup
	$(PY) .ci/freeze_constraints.py

clean:
	rm -rf $(VENV) runs
