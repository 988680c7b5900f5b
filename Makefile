# ThreePlanes Workbench. The README's two commands: `make demo` and `make test`.
PY      := /usr/bin/python3
# FreeCAD leaves Python's buffered output unwritten when a script ends with sys.exit or
# os._exit into a pipe or file; unbuffered output reaches the tests' logs on any machine.
export PYTHONUNBUFFERED := 1
BUILD   := build
# FreeCAD runs with a private HOME in which the checkout is the installed addon.
FC_HOME := $(abspath $(BUILD))/freecad-home
FC_MOD  := $(FC_HOME)/.local/share/FreeCAD/Mod
USER_MOD := $(HOME)/.local/share/FreeCAD/Mod

.PHONY: all deps demo test test-engine test-document test-gui test-debian13 bench install uninstall \
        clean

all: test

deps:
	@scripts/ensure-debian-packages.sh

demo: deps
	$(PY) -m ThreePlanesWorkbench demo

test: deps
	@rc=0; \
	$(MAKE) --no-print-directory test-engine   || rc=1; \
	$(MAKE) --no-print-directory test-document || rc=1; \
	$(MAKE) --no-print-directory test-gui      || rc=1; \
	if [ $$rc -ne 0 ]; then echo "make test: FAILED"; else echo "make test: all levels passed"; fi; \
	exit $$rc

# The engine level on every core when pytest-xdist is there (Debian's
# python3-pytest-xdist; the suite runs alike without it), BLAS on one thread per
# worker (the tests' matrices are small: more threads only contend). One worker more
# than the cores: the grblHAL firmware's module, collected first (tests/engine/conftest.py),
# spends its minutes waiting on its serial lines, not computing. A quick loop
# while developing: make test-engine PYTEST_ARGS='-m "not slow"'.
XDIST   := $(shell $(PY) -c 'import os, xdist; print("-n", len(os.sched_getaffinity(0)) + 1, "--dist loadfile")' 2>/dev/null)
test-engine:
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
	  $(PY) -m pytest -q --import-mode=importlib -p no:cacheprovider $(XDIST) $(PYTEST_ARGS) tests/engine

$(FC_MOD)/ThreePlanes:
	mkdir -p $(FC_MOD)
	ln -sfn $(CURDIR) $(FC_MOD)/ThreePlanes

# FreeCAD's temporary files (the GUI's Start page leaves a thumbnail folder per
# launch) go to a folder of the run's own under build/, removed after the run.
test-document: $(FC_MOD)/ThreePlanes
	@mkdir -p $(BUILD); tmp=$$(mktemp -d $(abspath $(BUILD))/tmp.XXXXXX); \
	HOME=$(FC_HOME) TMPDIR=$$tmp TP_TEST_DIR=tests/document TP_TEST_PATTERN='tp_doc_*.py' \
	  freecadcmd tests/freecad_test_runner.py; rc=$$?; rm -rf "$$tmp"; exit $$rc

test-gui: $(FC_MOD)/ThreePlanes
	HOME=$(FC_HOME) BUILD=$(BUILD) tests/run_gui_tests.sh

# make test and make demo on Debian 13 (FreeCAD 1.0) in a Debian 13 root built once and
# cached outside the checkout, and a document saved by each FreeCAD opened by the
# other (root, and the network for the first build: scripts/debian13-root.sh).
test-debian13: deps
	@scripts/debian13-root.sh

bench: deps
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

install:
	mkdir -p $(USER_MOD)
	ln -sfn $(CURDIR) $(USER_MOD)/ThreePlanes
	@echo "Linked $(CURDIR) as $(USER_MOD)/ThreePlanes; restart FreeCAD and pick ThreePlanes."

uninstall:
	rm -f $(USER_MOD)/ThreePlanes

clean:
	rm -rf $(BUILD) demo-output
