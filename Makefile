# Two commands on a fresh machine: `make serve` and `make test`. Both create .venv and install first.
# Each target installs what it needs and no more: `serve` the runtime only, `test` and `bench` add their
# extras (one stamp per set, so `make serve` after `make test` installs nothing again).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
DEPS   := pyproject.toml clients/python/pyproject.toml

.PHONY: serve test bench openapi image-test clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(VENV)/.installed-runtime: $(DEPS) | $(PY)
	$(PY) -m pip install -q -e ./clients/python -e .
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed-runtime
	$(PY) -m pip install -q -e ./clients/python -e '.[test]'
	touch $@

$(VENV)/.installed-bench: $(VENV)/.installed-runtime
	$(PY) -m pip install -q -e ./clients/python -e '.[bench]'
	touch $@

serve: $(VENV)/.installed-runtime
	$(PY) -m service

test: $(VENV)/.installed-test
	bash scripts/find_chromium.sh
	$(PY) -m pytest -q

bench: $(VENV)/.installed-test $(VENV)/.installed-bench
	$(PY) bench/run_all.py

openapi: $(VENV)/.installed-runtime
	$(PY) -m service.openapi > openapi.yaml

image-test:
	bash scripts/image-test.sh

clean:
	rm -rf $(VENV) .pytest_cache
