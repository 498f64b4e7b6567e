# Two commands on a fresh machine (see README):
#   make repro   installs into .venv and runs `dvc repro` on the procedural default data set
#   make test    installs into .venv and runs the test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
UV_VERSION := 0.13.15

.PHONY: install repro test test-cluster test-blender blender-addon ci-repro clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	# torch first, pinned: the CPU wheel on disk; an unpinned torch would pull a CUDA build of several GB
	$(BIN)/python -m pip install --quiet torch==2.13.0
	# the rest through uv's resolver (about 10 s against pip's 60 on 2 cores; the same pinned set;
	# torch is already satisfied; with the bytecode pip would write: where PYTHONDONTWRITEBYTECODE
	# is set, modules without it are compiled again in every process): pip where uv cannot be had
	$(BIN)/python -m pip install --quiet uv==$(UV_VERSION) && \
	  $(BIN)/uv pip install --python $(BIN)/python --quiet --compile-bytecode -c constraints.txt -e '.[dev]' || \
	  $(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
	# the editable package's bytecode, once: where PYTHONDONTWRITEBYTECODE is set (CI machines), every
	# process (each stage, worker and CLI test) would otherwise compile srcurvann's modules again
	$(BIN)/python -m compileall -q src stages
	touch $(STAMP)

install: $(STAMP)

# prints each stage's wall time afterwards (stages DVC skipped as up to date are not listed)
repro: $(STAMP)
	@start=$$(date +%s); PATH="$(CURDIR)/$(BIN):$$PATH" $(BIN)/dvc repro; rc=$$?; \
	  echo "== wall time per stage (make repro)"; \
	  $(BIN)/srcurvann times --since $$start --total $$(( $$(date +%s) - start )); exit $$rc

test: $(STAMP)
	$(BIN)/python -m pytest -q -n $$(( $$(nproc) + 1 )) --dist worksteal -m "not cluster"

# a Dask scheduler and workers on loopback, in folders of their own (tests/test_cluster.py; about a minute)
test-cluster: $(STAMP)
	$(BIN)/python -m pytest -q -m cluster tests/test_cluster.py

# the Blender add-on (tests/test_blender.py) in real Blender: bpy, Blender as a Python module
# (4.5 for Python 3.11), in an environment of its own (about 1 GB), driving this one's srcurvann
BLENDER_VENV := .venv-blender
test-blender: $(STAMP)
	test -x $(BLENDER_VENV)/bin/python || $(PYTHON) -m venv $(BLENDER_VENV)
	$(BLENDER_VENV)/bin/python -m pip install --quiet 'bpy==4.5.*' 'pytest>=8'
	HOME=$(CURDIR)/$(BLENDER_VENV)/home SRCURVANN_ENGINE=$(CURDIR)/$(BIN)/srcurvann \
	  $(BLENDER_VENV)/bin/python -m pytest -q --noconftest -p no:cacheprovider tests/test_blender.py

# the add-on's installable zip (Blender: Edit > Preferences > Get Extensions > Install from Disk)
blender-addon:
	$(PYTHON) src/srcurvann/blender/build.py

clean:
	rm -rf data models metrics reports/select .pytest_cache
