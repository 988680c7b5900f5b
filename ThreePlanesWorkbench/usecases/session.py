"""A measurement session: planned from files, and its journal exported as the SPEC's files."""

import os

from ThreePlanesWorkbench.formats.atomic import all_or_none, make_folder
from ThreePlanesWorkbench.formats.tables import read_poses
from ThreePlanesWorkbench.motion.safety import DEFAULT_MAX_FEED, MotionLimits
from ThreePlanesWorkbench.motion.session import plan_session
from ThreePlanesWorkbench.usecases.outputs import check_output_folder, folder_files
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters

#: What an export writes into its folder: the SPEC's points, motors and poses.
SESSION_FILES = ("points.csv", "motors.csv", "poses.csv")


def export_files(folder):
    """The files an export writes into ``folder`` (none when not exporting)."""
    return folder_files(folder, SESSION_FILES)


def check_export(folder):
    """Refuse an export folder that cannot be made or whose files cannot be written."""
    check_output_folder(folder, SESSION_FILES)


def export_session(journal, folder, diagnostics=None):
    """Write the journal's recorded poses into ``folder`` as :data:`SESSION_FILES`.

    Checked first (the folder, and that the journal has a pose to export), then
    the three files are all new or, when a write fails, all as they were.
    Returns their paths.
    """
    check_export(folder)
    journal.exportable()  # before the folder is made
    make_folder(folder)
    points, motors, poses = export_files(folder)
    with all_or_none():
        journal.export(points, motors, poses, diagnostics=diagnostics)
    return points, motors, poses


def plan_session_files(params_path, poses_path, stroke=None, max_feed=DEFAULT_MAX_FEED, feed=None,
                       diagnostics=None, **options):
    """``(params, limits, header)``: the robot of ``params_path``, its
    ``MotionLimits`` and the journal header of a session over the poses of
    ``poses_path``, every pose checked (``MoveRefused`` names the poses file's
    line). ``stroke``, ``max_feed`` and ``feed`` as ``MotionLimits.for_params``;
    ``options`` (port, dialect, ...) go to the header.
    """
    params = read_parameters(params_path, diagnostics=diagnostics)
    limits = MotionLimits.for_params(params, stroke, max_feed, source=params_path)
    limits.feed(feed)
    return params, limits, plan_session_poses(params, limits, poses_path, **options)


def plan_session_poses(params, limits, poses_path, **options):
    """The journal header of a session of the robot ``params`` within ``limits``
    (``MotionLimits``) over the poses of ``poses_path``, every pose and every move
    from home checked (``MoveRefused`` names the poses file's line); ``options``
    (port, dialect, ...) and the poses file go to the header. The command line's
    ``robot session run`` and the panel's Run plan with it."""
    table = read_poses(poses_path)
    numbers, vectors = table
    return plan_session(params, numbers, vectors, limits, source=poses_path,
                        lines=table.lines, poses_file=os.path.abspath(poses_path), **options)
