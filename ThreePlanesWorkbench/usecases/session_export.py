"""Export a measurement session: its journal's recorded poses as the SPEC's points, motors, poses."""

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements
from ThreePlanesWorkbench.formats.atomic import all_or_none
from ThreePlanesWorkbench.formats.output_paths import make_folder
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.formats.tables import write_motors, write_poses
from ThreePlanesWorkbench.usecases.outputs import check_output_folder, folder_files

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
    exportable_poses(journal)  # before the folder is made
    make_folder(folder)
    points, motors, poses = export_files(folder)
    with all_or_none():
        write_session_files(journal, points, motors, poses, diagnostics=diagnostics)
    return points, motors, poses


def exportable_poses(journal):
    """The recorded poses ``{number: record}`` of ``journal``; InputError when there is
    none to export."""
    recorded = journal.recorded()
    if not recorded:
        raise InputError("the journal has no recorded pose to export", file=journal.path)
    return recorded


def write_session_files(journal, points_path, motors_path, poses_path=None, diagnostics=None):
    """Write the SPEC's points CSV and motors CSV (read-back h) of ``journal``'s recorded
    poses, in plan order; optionally the planned poses.

    Planes recorded without points, which the CSV cannot hold, are told to
    ``diagnostics`` (``core.diagnostics``).
    """
    diagnostics = collector(diagnostics)
    recorded = exportable_poses(journal)
    order = [p.number for p in journal.plan() if p.number in recorded]
    measurements = journal.measurements()
    fitted_only = [(p.pose, p.label) for p in measurements.planes if len(p.xyz) == 0]
    if fitted_only:
        diagnostics.warn(f"{len(fitted_only)} plane(s) were recorded as fitted planes without "
                         f"points and cannot go into the points CSV", file=journal.path)
        measurements = Measurements([p for p in measurements.planes if len(p.xyz)])
    measurements.planes.sort(key=lambda p: (order.index(p.pose), p.label))
    h = [recorded[n]["h_read"] for n in order]
    write_points_csv(points_path, measurements)
    write_motors(motors_path, order, h)
    if poses_path:
        write_poses(poses_path, order, [recorded[n]["target"] for n in order])
