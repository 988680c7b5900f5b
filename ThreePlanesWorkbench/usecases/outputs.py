"""The output rules every job follows (README "How the code is laid out").

- No output is one of the inputs, nor a file a folder input would read
  (:func:`check_outputs_spare_inputs`).
- Every output is checked writable before the work starts, so that a refusal
  comes before minutes of computing or hours of measuring, and a second output
  refused leaves no first one (:func:`check_output_files`,
  :func:`check_output_folder`).
- A job's outputs are all written or none (``formats.atomic.all_or_none``).
"""

import os

from ThreePlanesWorkbench.formats.output_paths import check_folder, check_not_input, check_writable
from ThreePlanesWorkbench.formats.load import read_from_folder


def check_outputs_spare_inputs(outputs, inputs):
    """``formats.output_paths.check_not_input`` with the folder rule of probe points
    (``--points DIR``, ``--cmm watch:DIR``): the one check of every job on its outputs."""
    check_not_input(outputs, inputs, folder_reads=read_from_folder)


def check_output_files(paths):
    """Refuse (``InputError``) any of ``paths`` (None: not asked for) that cannot be written."""
    for path in paths:
        if path:
            check_writable(path)


def folder_files(folder, names):
    """The paths of ``names`` in ``folder`` (none when ``folder`` is None)."""
    return [os.path.join(folder, name) for name in names] if folder else []


def check_output_folder(folder, names):
    """Refuse a folder that cannot be made, or an existing one whose files ``names``
    cannot be written."""
    check_folder(folder)
    if os.path.isdir(folder):
        check_output_files(folder_files(folder, names))
