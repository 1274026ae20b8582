# Every target installs into .venv on first use, so a fresh clone needs nothing else.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# One BLAS thread: the solver loop is sequential and the machines are shared.
export OMP_NUM_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1
export NUMBA_CACHE_DIR ?= $(CURDIR)/.numba_cache

.PHONY: install test bench demo clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python bench/bench.py

# The main job on a shipped recipe: mesh, frames, preview and manifest under outputs/demo/.
demo: $(STAMP)
	$(BIN)/growcli run recipes/demo.yaml -o outputs
	@echo "mesh:     outputs/demo/demo.ply (and .glb)"
	@echo "frames:   outputs/demo/frames/"
	@echo "preview:  outputs/demo/demo.png"
	@echo "manifest: outputs/demo/manifest.json"

clean:
	rm -rf $(VENV) .numba_cache outputs/bench
