# Eigenmotion developer entry points. Every target sets up .venv from nothing first.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup test demo bench bench-index bench-template bench-build bench-capture bench-capture-synthetic lint clean assets docs extension

setup: $(STAMP)

# Re-install whenever the pins change; bpy needs CPython 3.11.
$(STAMP): requirements.txt
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), "Python 3.11 is required (bpy 5.0 wheels); found " + sys.version.split()[0]'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	touch $(STAMP)

test: setup
	$(PY) -m pytest

# The core pipeline on generated data, then the main job so far: the default
# motion database filmed from the bundled avatar.
demo: setup
	./eigenmotion demo
	./eigenmotion build --out build/demo/library.sqlite
	./eigenmotion info build/demo/library.sqlite

bench: bench-index bench-template bench-build bench-capture bench-capture-synthetic

bench-index: setup
	$(PY) -m bench.index

bench-template: setup
	$(PY) -m bench.template

bench-build: setup
	$(PY) -m bench.build

# Needs ../shared/data/le2i and the default database (make demo writes it).
bench-capture: setup
	test -f build/demo/library.sqlite || ./eigenmotion build --out build/demo/library.sqlite --quiet
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(PY) -m bench.capture

bench-capture-synthetic: setup
	$(PY) -m bench.capture_synthetic

# Regenerate the bundled avatar .blend, then the contact sheet from it.
assets: setup
	$(PY) -m tools.make_assets

docs: setup
	$(PY) -m tools.contact_sheet

# One zip per platform in build/extension/dist, OpenCV wheels inside (downloads them).
extension: setup
	$(PY) -m tools.make_extension

lint: setup
	$(PY) -m ruff check .

clean:
	rm -rf $(VENV) build .pytest_cache
