"""A campaign measured on the digital twin, written as the SPEC's files (``simulate``).

The twin (``engine/simulate/twin.py``) measures; this writes what it measured into a
folder: ``points.csv`` (probe points with i,j,k), ``motors.csv``,
``nominal.json``, ``truth.json`` (the true parameters plus the twin's keys,
``engine.simulate.twin.DigitalTwin.campaign``) and ``true_poses.csv`` (the true bTp of
every pose).
"""

import os

from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.formats.tables import write_motors, write_poses
from ThreePlanesWorkbench.usecases.parameter_files import write_parameters

#: The files a campaign writes into its folder.
CAMPAIGN_FILES = ("points.csv", "motors.csv", "true_poses.csv", "nominal.json", "truth.json")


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
