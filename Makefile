# One-command set-up on a fresh Debian 12 machine, idempotent: a second call takes seconds.
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
VULKAN := $(VENV)/.vulkan-ok
METHOD ?= gem

.PHONY: setup test run lint bench clean

setup: $(STAMP) $(VULKAN)

$(VENV)/bin/python:
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

# torch first, pinned to the CPU wheel on disk, so the package's torch range is already met
$(STAMP): pyproject.toml | $(VENV)/bin/python
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e '.[dev,ray]'
	touch $@

$(VULKAN): $(STAMP) .ci/setup_vulkan.sh
	bash .ci/setup_vulkan.sh $(PY)
	touch $@

test: setup
	$(PY) -m pytest -q

run: setup
	$(PY) -m llftc_bench.run --method $(METHOD)

lint: setup
	$(VENV)/bin/ruff check llftc_bench tests benchmarks

bench: setup
	$(PY) benchmarks/actions.py

clean:
	rm -rf $(VENV) runs
