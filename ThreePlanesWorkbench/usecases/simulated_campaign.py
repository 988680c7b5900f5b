"""A campaign measured on the digital twin, written as the SPEC's files (``simulate``).

The twin (``engine/simulate/twin.py``, with the effects of
``engine/simulate/twin_effects.py`` asked for) is driven to poses drawn at random,
home measured again among them when asked; this writes what it measured into a
folder: ``points.csv`` (probe points with i,j,k), ``motors.csv``,
``nominal.json``, ``truth.json`` (the true parameters plus the twin's keys,
``engine.simulate.twin.DigitalTwin.campaign``) and ``true_poses.csv`` (the true bTp of
every pose).
"""

import os

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.simulate import twin_effects as effects
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.formats.tables import write_motors, write_poses
from ThreePlanesWorkbench.usecases.parameter_files import write_parameters

#: The files a campaign writes into its folder.
CAMPAIGN_FILES = ("points.csv", "motors.csv", "true_poses.csv", "nominal.json", "truth.json")


def simulation_twin(seed, noise_um, points_per_plane, layout, drive_errors=False,
                    screw_pitch_mm=effects.SCREW_PITCH_MM, load_n=0.0, gravity=effects.GRAVITY,
                    drift_um=0.0):
    """The twin of ``seed`` that ``simulate`` measures: CMM noise ``noise_um`` (um per
    coordinate), ``points_per_plane`` touched in ``layout`` ("spread" or "random"), and
    the effects asked for drawn at their default magnitudes from the effects' own stream
    of the seed (the geometry stays the plain twin's): ball-screw drive errors at
    ``screw_pitch_mm`` (mm) when ``drive_errors``, a load of ``load_n`` (N, none when 0)
    along ``gravity`` (a direction in the base frame), a drift of ``drift_um`` (um over
    the session, none when 0).
    """
    rng = np.random.default_rng([seed, 15])   # the effects' own stream: same geometry
    return effects.make_effects_twin(
        seed=seed, noise_um=noise_um, points_per_plane=points_per_plane,
        layout=layout,
        drives=effects.random_drives(rng, pitch_mm=screw_pitch_mm) if drive_errors
        else None,
        load=effects.random_load(rng, weight_n=load_n, gravity=gravity) if load_n
        else None,
        drift=effects.random_drift(rng, drift_um) if drift_um else None)


def campaign_motors(twin, poses, translation_mm, rotation_deg, repeat_home=0):
    """The motor displacements (K x 6, mm) of a campaign: home, then ``poses`` poses the
    nominal robot is driven to, drawn uniformly within +-``translation_mm`` and
    +-``rotation_deg`` (``twin.calibration_motors``); with ``repeat_home`` N, home again
    after every N poses and at the end (what drift estimation needs). An
    :class:`InputError` when the twin cannot reach that many poses so far out.
    """
    try:
        h = twin.calibration_motors(poses, translation_mm, rotation_deg)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if repeat_home:
        rows = [h[:1]]
        for start in range(1, len(h), repeat_home):
            rows += [h[start:start + repeat_home], np.zeros((1, 6))]
        h = np.vstack(rows)
    return h


def write_simulated_campaign(twin, folder, h_list, outliers=0, outlier_um=30.0):
    """Measure ``twin`` at the motor displacements ``h_list`` (K x 6, mm) and write
    the campaign into ``folder`` (made when missing) as :data:`CAMPAIGN_FILES`;
    ``outliers`` probe points mis-touched by ``outlier_um`` (um). Returns the
    :class:`~ThreePlanesWorkbench.core.points.Measurements` written.
    """
    campaign = twin.campaign(h_list, outliers=outliers, outlier_um=outlier_um)
    os.makedirs(folder, exist_ok=True)
    write_points_csv(os.path.join(folder, "points.csv"), campaign.measurements)
    write_motors(os.path.join(folder, "motors.csv"), campaign.poses, campaign.h)
    write_poses(os.path.join(folder, "true_poses.csv"), campaign.poses, campaign.true_poses)
    write_parameters(os.path.join(folder, "nominal.json"), campaign.nominal)
    write_parameters(os.path.join(folder, "truth.json"), campaign.truth)
    return campaign.measurements
