"""Engine tests run under Debian's /usr/bin/python3 without FreeCAD; the checkout is the import root."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)
