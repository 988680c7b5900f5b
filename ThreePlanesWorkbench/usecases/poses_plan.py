"""The Drive the robot panel's plan: K poses for a nominal held in memory, written as the
SPEC's poses CSV (home first), and what they predict for the calibration, in words.

The planner is ``engine.plan.planning.plan_poses`` with the default CMM (1 um, four
points a plane) and a fixed seed, so that the same inputs give the same plan; the
``plan`` command plans from a nominal file with every option (``usecases.plan``).
Poses in mm and degrees, errors in um and arc minutes.
"""

import numpy as np

from ThreePlanesWorkbench.core.units import ARCMIN_PER_RAD
from ThreePlanesWorkbench.engine.identify.identifiability import (EQUATIONS_PER_POSE,
                                                                  more_poses_needed)
from ThreePlanesWorkbench.engine.plan import planning
from ThreePlanesWorkbench.formats.tables import write_poses

#: Seed of the planner's random candidates: the same panel inputs give the same plan.
PLAN_SEED = 0


def plan_poses_file(nominal, count, limits, path, criterion, progress=None):
    """Plan ``count`` poses (home first) for the RobotParameters ``nominal`` within the
    ``WorkspaceLimits`` ``limits`` by ``criterion`` ("I" or "D"), write them to ``path``
    and return the ``Plan``; ``progress(fraction, message)`` as the planner calls it."""
    plan = planning.plan_poses(nominal, count, limits,
                               rng=np.random.default_rng(PLAN_SEED),
                               random_plans=0, progress=progress, criterion=criterion)
    write_poses(path, np.arange(count), plan.poses)  # home first, as planned
    return plan


def predicted_error_words(plan, count):
    """``(text, bounded)``: the pose error ``plan`` predicts after the calibration, or why
    it is unbounded (the limits determine too few unknowns, or ``count`` poses are too
    few: how many at least), and whether it is bounded."""
    predicted = plan.predicted
    bounded = bool(np.isfinite(predicted.position_rms_mm))
    if bounded:
        text = (f"predicted post-calibration pose error "
                f"{predicted.position_rms_mm * 1000:.2f} um, "
                f"{predicted.orientation_rms_rad * ARCMIN_PER_RAD:.3f}' (RMS per axis "
                f"over {plan.held_out} poses, CMM noise 1 um)")
    elif plan.identifiable < plan.unknowns:
        text = (f"predicted post-calibration pose error unbounded: poses within these "
                f"limits determine only {plan.identifiable} of the {plan.unknowns} "
                f"unknowns whatever their number; widen the translation or rotation")
    else:
        needed = count + more_poses_needed(plan.rank, plan.unknowns)
        text = (f"predicted post-calibration pose error unbounded: {count} poses "
                f"determine {plan.rank} of the {plan.unknowns} unknowns; the "
                f"calibration needs at least {needed} poses (home included; each "
                f"pose adds at most {EQUATIONS_PER_POSE}): plan {needed} or more")
    return text, bounded
