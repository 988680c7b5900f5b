"""One entry point for probe points from any supported file or folder."""

import os

from ThreePlanesWorkbench.errors import InputError
from ThreePlanesWorkbench.formats.csv_points import read_points_csv
from ThreePlanesWorkbench.formats.points import Measurements

#: Reader by file extension (lower case). CMM formats register here as they are built.
READERS = {".csv": read_points_csv, ".txt": read_points_csv}


def read_points(paths, plane_map=None):
    """Read probe points from one or more files or folders.

    Parameters
    ----------
    paths : str or list of str
        CSV files, CMM files (one pose each) or folders of them.
    plane_map : dict, optional
        ``{cmm_label: 'alpha'|'beta'|'gamma'}`` (see ``points.parse_plane_map``).

    Returns
    -------
    Measurements
        Labels mapped to plane names where possible.
    """
    if isinstance(paths, str):
        paths = [paths]
    files = []
    for path in paths:
        if os.path.isdir(path):
            entries = sorted(os.path.join(path, n) for n in os.listdir(path))
            found = [e for e in entries if os.path.splitext(e)[1].lower() in READERS]
            if not found:
                raise InputError("the folder holds no file of a known format "
                                 f"({', '.join(sorted(READERS))})", file=path)
            files += found
        elif not os.path.exists(path):
            raise InputError("no such file or folder", file=path)
        else:
            files.append(path)
    merged = Measurements()
    for path in files:
        ext = os.path.splitext(path)[1].lower()
        reader = READERS.get(ext)
        if reader is None:
            raise InputError(f"unknown file type {ext or '(none)'!r} "
                             f"(known: {', '.join(sorted(READERS))})", file=path)
        for plane in reader(path).planes:
            merged.add(plane)
    return merged.mapped(plane_map)
