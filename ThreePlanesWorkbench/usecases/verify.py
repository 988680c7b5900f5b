"""The paper's verification (IV.B): pose errors reached - desired, from CMM points."""

from ThreePlanesWorkbench.core.diagnostics import gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.verify.verification import COMPONENTS, verify_measured
from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.formats.tables import format_table, read_poses
from ThreePlanesWorkbench.usecases.campaign_points import read_campaign_points
from ThreePlanesWorkbench.usecases.outputs import check_outputs_spare_inputs


def verify_campaign(desired, points, before_points=None, out=None, plane_map=None, units=None,
                    pose=None, diagnostics=None, skip_unmapped=False):
    """Verify the poses of ``desired`` (poses CSV) reached as ``points`` measured them.

    ``before_points``: the same desired poses driven with the nominal model (the
    paper's Table II compares both). ``out`` gets the per-pose errors
    ``run,pose,x,y,z,phi,theta,psi`` (um, arc-minutes). Returns
    ``[(run name, Verification)]``, ``before`` first when given; the readers'
    diagnostics go to ``diagnostics``; ``skip_unmapped`` as ``read_campaign_points``.
    """
    diagnostics = gathering(diagnostics)
    inputs = [desired] + list(points) + list(before_points or [])
    check_outputs_spare_inputs([out], inputs)
    numbers, vectors = read_poses(desired)
    wanted = {int(p): v for p, v in zip(numbers, vectors)}

    def errors(paths):
        measurements = read_campaign_points(paths, plane_map, units, pose, diagnostics,
                                            skip_unmapped=skip_unmapped)
        try:
            return verify_measured(None, wanted, measurements, diagnostics=diagnostics)
        except InputError as exc:
            raise exc.located(file=", ".join(paths)) from None

    runs = [("after", errors(points))]
    if before_points:
        runs.insert(0, ("before", errors(before_points)))
    if out:
        rows = [[name, p, *map(float, e)]
                for name, result in runs for p, e in zip(result.poses, result.errors)]
        write_text_atomic(out, format_table(["run", "pose", *COMPONENTS], rows))
    return runs
