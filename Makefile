# The two quick-start commands: `make reproduce` and `make test`. Both create .venv if missing.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
OUT    ?= results
ARGS   ?=

.PHONY: install reproduce quick test test-long bench clean

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

install: $(VENV)/.installed

reproduce: install  ## every figure at the paper's size into results/
	$(PY) -m spiking_obs reproduce all --out $(OUT) $(ARGS)

quick: install  ## every figure at reduced size (minutes)
	$(PY) -m spiking_obs reproduce all --quick --out $(OUT) $(ARGS)

test: install  ## the default suite (no `long` tests)
	$(PY) -m pytest $(ARGS)

test-long: install  ## paper-size learning and figure runs
	$(PY) -m pytest -m long $(ARGS)

bench: install
	$(PY) benchmarks/bench_liquids.py
	$(PY) benchmarks/bench_closed_loop.py

clean:
	rm -rf $(VENV) results .pytest_cache
