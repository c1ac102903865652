# The two quick-start commands: `make reproduce` and `make test`. Both create .venv if missing.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
OUT    ?= results
ARGS   ?=
QUICK  ?= 1
TARGET ?=
KERNEL ?= spiking-obs
KERNEL_INSTALL ?= --sys-prefix
LAB    ?= $(PY) -m jupyter lab

.PHONY: install reproduce quick test test-long bench clean lab notebooks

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

# The default suite runs one worker per core (pytest-xdist); a test file stays on one worker, so its
# module fixtures are built once (tests/conftest.py gives every test its module's xdist_group, or
# one shared by the modules that reuse the same trained policy); it starts the slow modules first.
PYTEST_PARALLEL ?= -n auto --dist loadgroup --no-loadscope-reorder

test: install  ## the default suite (no `long` tests), one worker per core
	$(PY) -m pytest $(PYTEST_PARALLEL) $(ARGS)

test-long: install  ## paper-size learning and figure runs
	$(PY) -m pytest $(PYTEST_PARALLEL) -m long $(ARGS)

bench: install
	$(PY) benchmarks/bench_liquids.py
	$(PY) benchmarks/bench_closed_loop.py

$(VENV)/.notebooks: $(VENV)/.installed pyproject.toml
	$(PY) -m pip install --quiet -e '.[test,notebooks]'
	touch $@

lab: $(VENV)/.notebooks  ## JupyterLab on notebooks/, this environment registered as kernel "spiking-obs"
	$(PY) -m ipykernel install $(KERNEL_INSTALL) --name $(KERNEL) --display-name "Python ($(KERNEL))"
	$(LAB) --notebook-dir=notebooks $(ARGS)

notebooks: $(VENV)/.notebooks  ## execute every notebook (QUICK=0: paper size); HTML gallery in results/notebooks/
	$(PY) -m spiking_obs.runner.gallery --notebooks notebooks --out $(OUT)/notebooks \
		$(if $(filter 0,$(QUICK)),--paper) $(if $(TARGET),--target $(TARGET)) $(ARGS)

clean:
	rm -rf $(VENV) results .pytest_cache
