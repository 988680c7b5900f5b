"""One entry point for probe points from any supported file or folder.

``--points`` of ``planes``, ``frames`` and ``calibrate`` goes through
:func:`read_points`. A CSV may hold many poses; a DMIS or QIF file, or a plain
point export without a pose column, holds one pose, numbered by the last
integer of its file name unless the user says otherwise (``pose=``).
"""

import os
import re
import stat

from ThreePlanesWorkbench.core.diagnostics import gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import map_planes
from ThreePlanesWorkbench.formats.csv_points import file_table_kind, read_points_csv
from ThreePlanesWorkbench.formats.dmis import read_dmis
from ThreePlanesWorkbench.core.points import Measurements
from ThreePlanesWorkbench.formats.qif import read_qif

#: Reader by file extension (lower case); each is ``reader(path, units=, pose=, diagnostics=)``.
READERS = {
    ".csv": read_points_csv, ".txt": read_points_csv, ".tsv": read_points_csv,
    ".xyz": read_points_csv, ".asc": read_points_csv,
    ".dmi": read_dmis, ".dmo": read_dmis, ".dms": read_dmis,
    ".qif": read_qif,
}

#: What a table of the project (``tables.PROJECT_TABLES``) holds, for the folder note.
TABLE_NAMES = {"planes": "fitted planes", "poses": "poses", "motors": "motor displacements"}


def read_points(paths, plane_map=None, units=None, pose=None, diagnostics=None,
                skip_unmapped=False, progress=None):
    """Read probe points from one or more files or folders.

    Parameters
    ----------
    paths : str or list of str
        CSV/ASCII files, CMM files (one pose each) or folders of them (the
        folder's files of a known type, in natural order, but for the
        project's motors, poses and planes tables, which are skipped, as are
        files of no known type, with one warning).
    plane_map : dict, optional
        ``{cmm_label: 'alpha'|'beta'|'gamma'}`` (see ``core.plane_map.parse_plane_map``).
    units : {'mm', 'inch'}, optional
        Units of files that do not declare theirs (a file that declares other
        units is an error).
    pose : int or dict, optional
        The pose of the one file read, or ``{file path or name: pose}``, instead
        of the number in the file name.
    diagnostics : core.diagnostics.Diagnostics, optional
        Also given what the readers find odd (see ``core.diagnostics``).
    skip_unmapped : bool
        With a ``plane_map``, leave out (and tell of) the plane features it does
        not name instead of refusing them (``core.plane_map.map_planes``).
    progress : callable, optional
        ``progress(bytes read, total bytes or None)`` over all the files (None:
        a pipe among them), called as a CSV is read and after each other file.

    Returns
    -------
    Measurements
        Labels mapped to plane names where possible, with the readers'
        ``diagnostics``.

    Raises :class:`InputError` for a file or folder that does not exist, an
    unknown file type, bad content (see the readers), the same plane of the
    same pose given by two files, map labels that match no plane and plane
    features the map does not name (unless ``skip_unmapped``).
    """
    diagnostics = gathering(diagnostics)
    if isinstance(paths, str):
        paths = [paths]
    files = _files(paths, diagnostics)
    poses = _poses(files, pose)
    merged = Measurements(diagnostics=diagnostics)
    origin = {}
    sizes = [_size(path) for path in files]
    total = None if None in sizes else sum(sizes)
    done = 0
    for path, size in zip(files, sizes):
        ext = os.path.splitext(path)[1].lower()
        reader = READERS.get(ext)
        if reader is None:
            raise InputError(f"unknown file type {ext or '(none)'!r} "
                             f"(known: {', '.join(sorted(READERS))})", file=path)
        options = dict(units=units, pose=poses.get(path), diagnostics=diagnostics)
        if progress is not None and reader is read_points_csv:
            # The CSV reader streams and tells its bytes; a DMIS or QIF file holds
            # one pose and is read whole: progress after it.
            options["progress"] = lambda n, _, before=done: progress(before + n, total)
        read = reader(path, **options)
        done += size or 0
        if progress is not None:
            progress(done, total)
        for plane in read.planes:
            key = (plane.pose, plane.label.lower())
            if key in origin and origin[key] != path:
                raise InputError(f"pose {plane.pose}, plane {plane.label} is also given by "
                                 f"{origin[key]} (a duplicated pose?)", file=path,
                                 line=plane.where(0)[1])
            origin[key] = path
            merged.add(plane)
        merged.others += read.others
    return map_planes(merged, plane_map, skip_unmapped=skip_unmapped)


def read_from_folder(name):
    """Whether the file ``name`` of a folder of probe points is read: a file of a
    known type (:data:`READERS`) that is not hidden. The one rule of
    :func:`read_points` on a folder, a watched folder (``motion.cmm``), and the
    commands' check that no output lands among a folder's inputs."""
    return not name.startswith(".") and os.path.splitext(name)[1].lower() in READERS


def _files(paths, diagnostics):
    files = []
    for path in paths:
        if os.path.isdir(path):
            names = sorted((n for n in os.listdir(path) if not n.startswith(".")),
                           key=_natural)
            found = [os.path.join(path, n) for n in names
                     if read_from_folder(n) and os.path.isfile(os.path.join(path, n))]
            # A folder the project wrote (simulate's, demo's, a session export) also
            # holds its motors and poses tables: they are not probe points.
            tables = {f: kind for f in found if READERS[os.path.splitext(f)[1].lower()]
                      is read_points_csv and (kind := file_table_kind(f)) is not None}
            skipped = [n for n in names if os.path.join(path, n) not in found]
            found = [f for f in found if f not in tables]
            table_note = ", ".join(f"{os.path.basename(f)} ({TABLE_NAMES[kind]})"
                                   for f, kind in tables.items())
            if not found and tables:
                raise InputError(f"the folder holds no probe points, only the project's "
                                 f"tables: {table_note}", file=path)
            if not found:
                raise InputError("the folder holds no file of a known type "
                                 f"({', '.join(sorted(READERS))})", file=path)
            notes = []
            if skipped:
                notes.append(f"{len(skipped)} entr{'y' if len(skipped) == 1 else 'ies'} of no "
                             f"known type: {', '.join(skipped[:5])}"
                             f"{', ...' if len(skipped) > 5 else ''}")
            if tables:
                notes.append(f"{'tables that are' if len(tables) > 1 else 'a table that is'} "
                             f"not probe points: {table_note}")
            if notes:
                diagnostics.note("skipped " + "; and ".join(notes), file=path)
            files += found
        elif not os.path.exists(path):
            raise InputError("no such file or folder", file=path)
        else:
            files.append(path)
    if len(set(map(os.path.abspath, files))) < len(files):
        raise InputError("a file is given twice", file=", ".join(files))
    return files


def _size(path):
    """Bytes of a regular file; None for a pipe or what cannot be asked (read says why)."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    return info.st_size if stat.S_ISREG(info.st_mode) else None


def _poses(files, pose):
    """``{path: pose or None}`` from the ``pose`` option."""
    if pose is None:
        return {}
    if isinstance(pose, dict):
        out = {}
        for key, value in pose.items():
            matches = [f for f in files if key in (f, os.path.basename(f))
                       or os.path.abspath(key) == os.path.abspath(f)]
            if not matches:
                raise InputError(f"a pose is given for {key!r}, which is not among the files "
                                 "read")
            for f in matches:
                out[f] = value
        return out
    if len(files) != 1:
        raise InputError(f"one pose number given for {len(files)} files: give it per file "
                         "or name the files by pose", file=", ".join(files[:3]))
    return {files[0]: pose}


def _natural(name):
    """Sort key putting ``pose_2`` before ``pose_10``."""
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", name)]
