"""Run the unittest modules of one test folder inside FreeCAD (console or GUI).

Started by the Makefile as ``freecadcmd tests/freecad_test_runner.py`` (document
tests) or ``freecad tests/freecad_test_runner.py`` under Xvfb (GUI tests);
FreeCAD 0.20 refuses ``--pass``, so the folder and file pattern come from the
environment: ``TP_TEST_DIR`` (e.g. tests/document) and ``TP_TEST_PATTERN``
(e.g. ``tp_doc_*.py``). Prints a closing line ``freecad: N passed, N failed``
and exits 0 only when at least one test ran and none failed.
"""

import os
import sys
import unittest

test_dir = os.path.abspath(os.environ["TP_TEST_DIR"])
pattern = os.environ.get("TP_TEST_PATTERN", "tp_*.py")
root = os.path.dirname(os.path.dirname(test_dir))
for path in (root, test_dir):
    if path not in sys.path:
        sys.path.insert(0, path)

suite = unittest.defaultTestLoader.discover(test_dir, pattern=pattern, top_level_dir=test_dir)
if os.environ.get("TP_TEST_SELECT"):
    # e.g. TP_TEST_SELECT=tp_doc_planes to run one module while developing
    wanted = os.environ["TP_TEST_SELECT"]

    def _flatten(s):
        for t in s:
            yield from (_flatten(t) if isinstance(t, unittest.TestSuite) else [t])

    suite = unittest.TestSuite(t for t in _flatten(suite) if wanted in t.id())
# sys.__stdout__: in FreeCAD's GUI sys.stdout is FreeCAD's own console object, whose
# text does not get out before os._exit.
out = sys.__stdout__
result = unittest.TextTestRunner(stream=out, verbosity=2).run(suite)
failed = len(result.failures) + len(result.errors) + len(result.unexpectedSuccesses)
passed = result.testsRun - failed - len(result.skipped)
print(f"freecad: {passed} passed, {failed} failed, {len(result.skipped)} skipped", file=out)
out.flush()
sys.stdout.flush()
sys.stderr.flush()
sys.__stderr__.flush()
os._exit(0 if result.testsRun and not failed else 1)
