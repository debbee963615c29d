# Every target sets up what it needs on a fresh machine: the .venv (Python 3.11, bpy 5.0.1 and
# the pinned requirements-dev.txt) is made once; its stamp makes later runs skip the install.
# `make test` runs the whole suite; the Blender tests build the extension zip themselves
# (tests/blender/conftest.py calls tools/build.py, the same code as `make build`), so a test
# never installs a stale zip.

PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: venv browser demo test bench build clean

venv: $(STAMP)

$(STAMP): requirements-dev.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-dev.txt
	touch $@

demo: $(STAMP)
	$(PY) . demo --out demo_out

# The render test opens index.html in headless Chromium: Debian's package, installed once when
# missing (as root, or through sudo); without either, say what to run and stop.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

browser:
	@command -v chromium >/dev/null || { \
	  command -v apt-get >/dev/null && { [ -z "$(SUDO)" ] || command -v sudo >/dev/null; } || \
	    { echo "make: the index.html test needs Chromium: install Debian's package chromium"; exit 1; }; \
	  $(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq --no-install-recommends chromium; }

test: $(STAMP) browser
	$(PY) -m pytest

bench: $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -r bench/requirements-bench.txt || echo "bench: OpenCASCADE (cadquery-ocp) not installed"
	$(PY) bench/run.py

build: $(STAMP)
	$(PY) tools/build.py --output-dir dist

clean:
	rm -rf dist wheels demo_out
