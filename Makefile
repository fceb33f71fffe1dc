# Eigenmotion developer entry points. Every target sets up .venv from nothing first.
PYTHON ?= python3
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup test demo bench bench-index bench-template bench-build bench-capture bench-capture-synthetic bench-capture-rendered bench-capture-params bench-footage bench-keyed bench-long-take bench-shards default-db lint clean assets docs extension smoke-versions smoke-4.2 smoke-4.5

setup: $(STAMP)

# Re-install whenever the pins change; bpy needs CPython 3.11.
$(STAMP): requirements.txt
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), "Python 3.11 is required (bpy 5.0 wheels); found " + sys.version.split()[0]'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	touch $(STAMP)

test: setup
	$(PY) -m pytest

# One code path for Blender 4.2 LTS, 4.5 LTS and 5.0: register, build a small database,
# capture, key onto other rigs, install the zip, teach footage, in each older Blender's own venv.
SMOKE := tests/test_addon.py tests/test_keying.py tests/test_rigify.py tests/test_extension_install.py \
	tests/test_database_build.py::test_operator_and_cli_build_identical_databases \
	tests/test_capture.py::test_pick_up_footage_is_captured_as_pick_up \
	tests/test_footage_entries.py::test_cli_and_operator_add_the_same_entries tests/test_panels.py

.venv-%/.installed: requirements-%.txt
	test -x .venv-$*/bin/python || $(PYTHON) -m venv .venv-$*
	.venv-$*/bin/python -m pip install --quiet --disable-pip-version-check -r requirements-$*.txt
	touch $@

smoke-4.2: .venv-4.2/.installed
	.venv-4.2/bin/python -m pytest $(SMOKE)

smoke-4.5: .venv-4.5/.installed
	.venv-4.5/bin/python -m pytest $(SMOKE)

smoke-versions: smoke-4.2 smoke-4.5

# The core pipeline on generated data, then the main job so far: the default
# motion database filmed from the bundled avatar.
demo: setup
	./eigenmotion demo
	./eigenmotion build --out build/demo/library.sqlite
	./eigenmotion info build/demo/library.sqlite
	$(PY) -m tools.demo_footage build/demo/footage.avi
	./eigenmotion capture build/demo/footage.avi --db build/demo/library.sqlite \
		--plate build/demo/footage.plate.png --open assets/eigenmotion_avatar.blend \
		--armature EM_Avatar --blend build/demo/capture.blend --json build/demo/capture.json
	$(PY) -m tools.demo_footage --score build/demo/capture.json build/demo/footage.truth.json

# Every benchmark prints its table and keeps it in build/bench/<name>.txt (Blender's own
# log lines left out); `make bench` then pastes them all into docs/benchmarks.md.
BENCH_OUT := build/bench
BENCH_LOG := grep --line-buffered -Ev '^([0-9]{2}:[0-9]{2}\.[0-9]{3} |EGL Error)' | tee

bench: bench-index bench-template bench-build bench-capture bench-capture-synthetic bench-capture-rendered bench-capture-params bench-footage bench-keyed bench-long-take bench-shards
	$(PY) -m tools.paste_bench

# Real queries against a million-entry database filmed from ../shared/data/mocap (cached in
# build/index-corpus/, ~45 GB and ~40 min the first time), one thread for every method.
$(VENV)/.bench-installed: requirements-bench.txt $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-bench.txt
	touch $@

bench-index: default-db $(VENV)/.bench-installed
	@mkdir -p $(BENCH_OUT)
	set -o pipefail; OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(PY) -u -m bench.index 2>&1 | \
		$(BENCH_LOG) $(BENCH_OUT)/index.txt

bench-template: setup
	@mkdir -p $(BENCH_OUT)
	set -o pipefail; $(PY) -u -m bench.template 2>&1 | $(BENCH_LOG) $(BENCH_OUT)/template.txt

bench-build: setup
	@mkdir -p $(BENCH_OUT)
	set -o pipefail; $(PY) -u -m bench.build 2>&1 | $(BENCH_LOG) $(BENCH_OUT)/build.txt

# The default database (make demo writes it too); capture benchmarks need ../shared/data/le2i.
default-db: setup
	@mkdir -p $(BENCH_OUT)
	$(MAKE) --no-print-directory build/demo/library.sqlite

# Rebuilt whenever the avatar, its motions or the build code change, so no benchmark
# measures a database made from older motions.
build/demo/library.sqlite: assets/eigenmotion_avatar.blend $(shell find core addon -name "*.py")
	@mkdir -p $(@D)
	./eigenmotion build --out $@ --quiet

# The real-time target is for one core: pinned to one where taskset exists (Linux), since
# BLAS and OpenCV's pools are one thread here but FFmpeg's decoder threads are not.
ONE_CORE := $(shell command -v taskset >/dev/null 2>&1 && echo taskset -c 0)

bench-capture: default-db
	set -o pipefail; OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(ONE_CORE) $(PY) -u -m bench.capture 2>&1 | \
		$(BENCH_LOG) $(BENCH_OUT)/capture.txt

bench-capture-synthetic: setup
	@mkdir -p $(BENCH_OUT)
	set -o pipefail; $(PY) -u -m bench.capture_synthetic 2>&1 | \
		$(BENCH_LOG) $(BENCH_OUT)/capture-synthetic.txt

# Blender-rendered real mocap; renders are cached in build/rendered (first run: minutes).
bench-capture-rendered: default-db
	@mkdir -p $(BENCH_OUT)
	set -o pipefail; OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(PY) -u -m bench.capture_rendered 2>&1 | \
		grep --line-buffered -Ev 'zero length node|parsing bvh|importing to blender|^Fra:|Saved: |^ Time: |\| INFO: |^[0-9.]*$$' | \
		$(BENCH_LOG) $(BENCH_OUT)/capture-rendered.txt

# Build options judged on the rendered clips and both Le2i rooms (issue 15); about 25 minutes
# once the rendered clips are cached (bench-capture-rendered renders them).
bench-capture-params: bench-capture-rendered
	set -o pipefail; OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(PY) -u -m bench.capture_params 2>&1 | \
		grep --line-buffered -Ev 'zero length node|parsing bvh|importing to blender|^Fra:|Saved: |^ Time: |\| INFO: |^[0-9.]*$$|^Read |^Info' | \
		$(BENCH_LOG) $(BENCH_OUT)/capture-params.txt

bench-footage: default-db
	set -o pipefail; OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(PY) -u -m bench.footage_entries 2>&1 | \
		$(BENCH_LOG) $(BENCH_OUT)/footage.txt

# Scripted avatar takes with a known path and camera, then Le2i (issue 16); a few minutes.
bench-keyed: default-db
	set -o pipefail; $(PY) -u -m bench.keyed 2>&1 | grep --line-buffered -Ev '\| INFO: |Read blend|^Info: Successfully generated' | \
		$(BENCH_LOG) $(BENCH_OUT)/keyed.txt

# add-footage of 1-10 minute generated takes: peak memory (issue 17); under a minute or two.
bench-long-take: setup
	@mkdir -p $(BENCH_OUT)
	set -o pipefail; $(PY) -u -m bench.long_take 2>&1 | $(BENCH_LOG) $(BENCH_OUT)/long-take.txt

# The default library built whole, then as 2 shards at once and merged (issue 18); a minute.
bench-shards: setup
	@mkdir -p $(BENCH_OUT)
	set -o pipefail; $(PY) -u -m bench.shards 2>&1 | $(BENCH_LOG) $(BENCH_OUT)/shards.txt

# Regenerate the bundled avatar .blend, then the contact sheet from it.
assets: setup
	$(PY) -m tools.make_assets

docs: setup
	$(PY) -m tools.contact_sheet
	$(MAKE) --no-print-directory build/demo/library.sqlite
	$(PY) -m tools.readme_figures

# One zip per platform in build/extension/dist, OpenCV wheels inside (downloads them).
extension: setup
	$(PY) -m tools.make_extension

lint: setup
	$(PY) -m ruff check .

clean:
	rm -rf $(VENV) .venv-4.2 .venv-4.5 build .pytest_cache
