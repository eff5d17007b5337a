# Two commands on a fresh machine: `make serve` and `make test`. Both create .venv and install first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: serve test bench openapi clean

$(STAMP): pyproject.toml clients/python/pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ./clients/python -e '.[test,bench]'
	touch $(STAMP)

serve: $(STAMP)
	$(PY) -m service

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) bench/run_all.py

openapi: $(STAMP)
	$(PY) -m service.openapi > openapi.yaml

clean:
	rm -rf $(VENV) .pytest_cache
