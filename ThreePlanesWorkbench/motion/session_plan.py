"""Session plan: a measurement session's poses, each IK'd and checked, as its journal's header.

Before anything moves (paper II.B, IV.B), every planned pose's motor
displacements (mm) come from inverse kinematics of the parameters and are
checked within the strokes (:mod:`.safety`), and the whole sequence of moves,
from home, is path-checked: a refusal (``MoveRefused``) names the pose and,
when the plan came from a poses CSV, its file and line. The header is the first
line of the session's journal (:mod:`.journal`).
"""

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.motion.journal import SCHEMA, timestamp
from ThreePlanesWorkbench.motion.safety import MoveRefused, check_paths, displacements_for_poses


def plan_session(params, pose_numbers, pose_vectors, limits, source=None, lines=None,
                 **options):
    """The journal header of a session: every pose IK'd and checked, and every move of the
    sequence (from home) path-checked (raises MoveRefused).

    ``source`` is the poses CSV the plan was read from and ``lines`` ``{pose: line}``
    (``read_poses(...).lines``): a refusal names the file and the line of the pose. ``options`` (port, dialect, feed, ...) are stored for
    information and resume.
    """
    numbers = [int(n) for n in pose_numbers]
    if len(set(numbers)) != len(numbers):
        raise InputError("the plan gives a pose number twice", file=source)

    def located(refused, pose):
        if source is None:
            return refused
        return MoveRefused(refused.message, file=source, line=(lines or {}).get(pose))

    vectors = np.atleast_2d(np.asarray(pose_vectors, dtype=float))
    try:
        h = displacements_for_poses(params, vectors, limits,
                                    labels=[f"pose {n}" for n in numbers])
    except MoveRefused as refused:
        index = getattr(refused, "pose_index", None)
        if index is None:
            raise
        raise located(refused, numbers[index]) from None
    # the whole sequence of moves, from home, before the session starts
    try:
        check_paths(params, np.vstack([np.zeros(6), h[:-1]]), h,
                    whats=[f"the move to pose {n}" for n in numbers])
    except MoveRefused as refused:
        raise located(refused, numbers[refused.move_index]) from None
    plan = [{"pose": n, "target": v.tolist(), "h": hk.tolist()}
            for n, v, hk in zip(numbers, vectors, h)]
    return {"record": "session", "schema": SCHEMA, "created": timestamp(),
            "params": params.to_dict(), "stroke": limits.stroke.tolist(),
            "max_feed": limits.max_feed, "plan": plan, "options": options}
