#!/usr/bin/env bash
# GUI tests: FreeCAD under Xvfb with the workbench installed in a private HOME.
# FreeCAD prints and swallows exceptions raised in commands, so the run also
# fails when its output holds a Python traceback.
set -uo pipefail
build=${BUILD:-build}
# Each run logs to a file of its own (several runs may share the build folder).
log="$build/gui-tests.$$.log"
mkdir -p "$build/screenshots"
# FreeCAD's Start page leaves a thumbnail folder in TMPDIR at every launch: a
# folder of this run's own, removed at the end, keeps them out of /tmp.
TMPDIR=$(mktemp -d "$PWD/$build/tmp.XXXXXX")
export TMPDIR
trap 'rm -rf "$TMPDIR"' EXIT
export QTWEBENGINE_CHROMIUM_FLAGS=--no-sandbox
export TP_TEST_DIR=tests/gui TP_TEST_PATTERN='tp_gui_*.py'
export TP_SCREENSHOTS="$PWD/$build/screenshots"
timeout 1200 xvfb-run -a -s "-screen 0 1280x1024x24" freecad tests/freecad_test_runner.py \
  > "$log" 2>&1
rc=$?
cat "$log"
if grep -q "Traceback" "$log"; then
  echo "gui tests: a Python traceback in FreeCAD's output (see $build/gui-tests.log)"
  rc=1
fi
cp "$log" "$build/gui-tests.log" && rm -f "$log"
exit $rc
