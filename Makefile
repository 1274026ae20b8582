# Every target installs into .venv on first use, so a fresh clone needs only Python 3.11; `make test`
# also needs node and npm, for the glTF validator it installs into .tools/ (no other target does).
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The Khronos glTF validator (npm, run with node) that tests/test_pipeline.py runs on every GLB.
TOOLS := .tools
GLTF_VALIDATOR_VERSION := 2.0.0-dev.3.10
GLTF_VALIDATOR := $(TOOLS)/.gltf-validator-$(GLTF_VALIDATOR_VERSION)
# One BLAS thread: the solver loop is sequential and the machines are shared.
export OMP_NUM_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1
export NUMBA_CACHE_DIR ?= $(CURDIR)/.numba_cache
# pytest rewrites the asserts of every test file and of hypothesis (its plugin: ~130 modules) in
# each process it starts, and caches the result as bytecode only when Python may write bytecode.
unexport PYTHONDONTWRITEBYTECODE
# Test processes: pytest-xdist workers, one a core of these 2-core machines (tests/conftest.py puts
# the tests that share a module fixture on one worker: --dist loadgroup).
TEST_WORKERS ?= 2
PYTEST := $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup

.PHONY: install test test-fast bench demo clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

$(GLTF_VALIDATOR):
	npm install --silent --no-audit --no-fund --prefix $(TOOLS) gltf-validator@$(GLTF_VALIDATOR_VERSION)
	touch $(GLTF_VALIDATOR)

# The validator is a prerequisite of the tests only: installed on the first `make test`, and again
# if .tools/ is removed or the pinned version changes, without redoing the Python install.
test: $(STAMP) $(GLTF_VALIDATOR)
	$(PYTEST)

# The inner loop: everything but the end-to-end files and the tests marked slow (tests/conftest.py).
test-fast: $(STAMP)
	$(PYTEST) -m "not e2e and not slow"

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
	rm -rf $(VENV) $(TOOLS) .numba_cache outputs/bench

# The paper's figure 2 as shipped recipes (docs/gallery.md): every gallery recipe at gallery quality
# into outputs/gallery/<name>/, its preview into docs/gallery/<name>.png, and each run's wall time and
# final vertex count into outputs/gallery/timings.txt.
GALLERY := sphere_spot_isotropic sphere_spot_anisotropic sphere_spot_twisted sphere_spot_branching mushroom mushroom_normalized leaf_from_stem pumpkin rim_leaf flower unmade_bed tablecloth cabbage_leaf plant tree branching_coral staghorn_coral shelf_fungus sea_slug kale celosia
.PHONY: gallery
gallery: $(STAMP)
	@mkdir -p docs/gallery outputs/gallery
	@: > outputs/gallery/timings.txt
	@for r in $(GALLERY); do \
	  echo "gallery: $$r"; \
	  t0=$$(date +%s.%N); \
	  $(BIN)/growcli run recipes/$$r.yaml -o outputs/gallery --quiet || exit 1; \
	  t1=$$(date +%s.%N); \
	  $(BIN)/growcli render outputs/gallery/$$r/$$r.ply -o docs/gallery/$$r.png || exit 1; \
	  $(BIN)/python -c "import json,sys; m=json.load(open(sys.argv[1])); print(f'{sys.argv[2]}: {float(sys.argv[4])-float(sys.argv[3]):.1f} s wall, {m[\"frames\"][-1][\"vertices\"]} vertices')" \
	    outputs/gallery/$$r/manifest.json $$r $$t0 $$t1 | tee -a outputs/gallery/timings.txt; \
	done
	@echo "gallery: plant_batch (8 seeds of recipes/plant.yaml)"
	@# from scratch: a rerun batch keeps verified variants, which would show the previous engine's plants
	@rm -rf outputs/gallery-batch
	@$(BIN)/growcli batch recipes/plant.yaml --variants 8 -o outputs/gallery-batch --quiet
	@cp outputs/gallery-batch/plant/contact_sheet.png docs/gallery/plant_batch.png
	@echo "gallery: coral_batch (8 seeds of recipes/branching_coral.yaml)"
	@$(BIN)/growcli batch recipes/branching_coral.yaml --variants 8 -o outputs/gallery-batch --quiet
	@cp outputs/gallery-batch/branching_coral/contact_sheet.png docs/gallery/coral_batch.png

# The pictures of docs/cookbook.md: each recipe in docs/cookbook/ grown into outputs/cookbook/, then
# drawn small into docs/cookbook/ with growcli render. Rerun after a change to the model.
COOKBOOK := bulb horn branches ruffle asset
.PHONY: cookbook
cookbook: $(STAMP)
	@mkdir -p docs/cookbook outputs/cookbook
	@for r in $(COOKBOOK); do \
	  echo "cookbook: $$r"; \
	  $(BIN)/growcli run docs/cookbook/$$r.yaml -o outputs/cookbook --quiet > /dev/null || exit 1; \
	done
	$(BIN)/growcli render outputs/cookbook/bulb --size 192 -o docs/cookbook/bulb.png
	$(BIN)/growcli render outputs/cookbook/horn --size 192 -o docs/cookbook/horn.png
	$(BIN)/growcli render outputs/cookbook/branches --size 192 -o docs/cookbook/branches.png
	$(BIN)/growcli render outputs/cookbook/ruffle --size 192 -o docs/cookbook/ruffle.png
	$(BIN)/growcli render outputs/cookbook/bulb --attribute growth --size 192 -o docs/cookbook/bulb_growth.png
	$(BIN)/growcli render outputs/cookbook/branches --views front,side,top,three_quarter --size 128 \
	  -o docs/cookbook/branches_views.png
	$(BIN)/growcli render outputs/cookbook/horn --views turntable:6 --size 96 -o docs/cookbook/horn_turntable.png
	$(BIN)/growcli render outputs/cookbook/asset/asset_LOD2.ply --views front,three_quarter --size 128 \
	  -o docs/cookbook/asset_LOD2_views.png
