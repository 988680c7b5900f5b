"""Plan a measurement session from files: a parameters file and a poses CSV to a journal header."""

import os

from ThreePlanesWorkbench.formats.tables import read_poses
from ThreePlanesWorkbench.motion.safety import DEFAULT_MAX_FEED, MotionLimits
from ThreePlanesWorkbench.motion.session_plan import plan_session
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters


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
