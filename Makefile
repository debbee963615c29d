# Every target sets up what it needs on a fresh machine: the .venv (Python 3.11, bpy 5.0.1 and
# the pinned requirements-dev.txt) is made once; its stamp makes later runs skip the install.
# `make test` runs the linter (`make lint`, ruff), then the whole suite; the Blender tests build
# the extension zip themselves (tests/blender/conftest.py calls tools/build.py, the same code as
# `make build`), so a test never installs a stale zip.
#
# Blender versions: the integration tests (tests/blender) run once per tested bpy module, each
# in its own venv: 5.0.1 in .venv, the others under .venvs/bpy-<version> (made on first use,
# stamped like .venv: bpy and the numpy that Blender ships, then requirements-dev.txt without
# its bpy / numpy lines). The engine tests (tests/core, tests/batch, tests/design) run once
# in .venv (numpy 1.26) and once in .venvs/numpy-2 (numpy 2, no bpy).
#   make test                       lint, engine tests (numpy 1.26 and 2) + tests/blender on
#                                   every version of BLENDERS
#   make test BLENDER=4.2.23        engine tests + tests/blender on that version only
#   make test-blender BLENDER=4.5.18   tests/blender on that version only

PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

BLENDERS := 4.2.23 4.5.18 5.0.1
BLENDER ?= $(BLENDERS)
# bpy and the numpy that Blender ships, per version (5.0.1: requirements-dev.txt)
PINS_4.2.23 := bpy==4.2.23 numpy==1.26.4
PINS_4.5.18 := bpy==4.5.18 numpy==1.26.4
VENVS := .venvs
venv_of = $(if $(filter 5.0.1,$(1)),$(VENV),$(VENVS)/bpy-$(1))
# one Blender suite takes 2-4 minutes here; a run that hangs (at exit, say) fails after this
TEST_TIMEOUT ?= 1200
PYTEST_ARGS ?=

.PHONY: venv browser demo lint test test-core test-numpy2 test-blender bench build clean clean-venvs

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

$(VENVS)/bpy-%/.installed: requirements-dev.txt
	@test -n "$(PINS_$*)" || { echo "make: Blender $* is not one of the tested versions (4.2.23 4.5.18 5.0.1)"; exit 2; }
	test -x $(VENVS)/bpy-$*/bin/python || $(PYTHON) -m venv $(VENVS)/bpy-$*
	grep -v -E '^(bpy|numpy)==' requirements-dev.txt > $(VENVS)/bpy-$*/requirements.txt
	$(VENVS)/bpy-$*/bin/python -m pip install --quiet --disable-pip-version-check \
	  $(PINS_$*) -r $(VENVS)/bpy-$*/requirements.txt
	touch $@

test: lint test-core test-numpy2 test-blender

# pyflakes and pycodestyle's errors (ruff.toml), before any test runs
lint: $(STAMP)
	$(PY) -m ruff check .

test-core: $(STAMP)
	timeout $(TEST_TIMEOUT) $(PY) -m pytest tests/core tests/batch tests/design $(PYTEST_ARGS)

# The engine on the numpy 2 line as well (Blender ships 1.26 today, but the engine is plain
# numpy and outside users run it on 2.x): test-core's folders again in a venv with numpy
# $(NUMPY2) and no bpy, numpy's deprecations made errors. The tests that run a bpy subcommand say they are
# skipped for want of bpy; test-core runs them.
NUMPY2 := 2.4.6
NUMPY2_VENV := $(VENVS)/numpy-2

$(NUMPY2_VENV)/.installed: requirements-dev.txt
	test -x $(NUMPY2_VENV)/bin/python || $(PYTHON) -m venv $(NUMPY2_VENV)
	grep -v -E '^(bpy|numpy)==' requirements-dev.txt > $(NUMPY2_VENV)/requirements.txt
	$(NUMPY2_VENV)/bin/python -m pip install --quiet --disable-pip-version-check \
	  numpy==$(NUMPY2) -r $(NUMPY2_VENV)/requirements.txt
	touch $@

test-numpy2: $(NUMPY2_VENV)/.installed
	timeout $(TEST_TIMEOUT) $(NUMPY2_VENV)/bin/python -m pytest tests/core tests/batch tests/design \
	  -W error::DeprecationWarning -rs $(PYTEST_ARGS)

# One pytest process per version, in that version's venv, bounded by TEST_TIMEOUT, in the order
# of BLENDER; each keeps its demo in one folder and compares it with the earlier versions' ones
# (tests/blender/test_demo.py: OI_BLENDERS, OI_DEMO_OUTPUTS).
test-blender: $(STAMP) browser $(foreach v,$(BLENDER),$(call venv_of,$(v))/.installed)
	@set -e; keep=$$(mktemp -d); trap 'rm -rf "$$keep"' EXIT; \
	for v in $(BLENDER); do \
	  echo "== tests/blender on bpy $$v"; start=$$(date +%s); \
	  venv=$$(case $$v in 5.0.1) echo $(VENV);; *) echo $(VENVS)/bpy-$$v;; esac); \
	  OI_BLENDERS="$(BLENDER)" OI_DEMO_OUTPUTS="$$keep" \
	    timeout $(TEST_TIMEOUT) $$venv/bin/python -m pytest tests/blender $(PYTEST_ARGS) || \
	    { rc=$$?; echo "make: tests/blender failed on bpy $$v (exit $$rc)"; exit $$rc; }; \
	  echo "== tests/blender on bpy $$v: $$(( $$(date +%s) - start )) s"; \
	done

bench: $(STAMP)
	$(PY) -m pip install --quiet --disable-pip-version-check -r bench/requirements-bench.txt || echo "bench: OpenCASCADE (cadquery-ocp) not installed"
	$(PY) bench/run.py

build: $(STAMP)
	$(PY) tools/build.py --output-dir dist

clean:
	rm -rf dist wheels demo_out

# the venvs of the other Blender versions (about 1 GB each)
clean-venvs:
	rm -rf $(VENVS)
