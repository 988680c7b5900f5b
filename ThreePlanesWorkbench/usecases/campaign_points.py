"""A campaign's probe points read with the options every command shares.

Apart from ``usecases.campaign`` on purpose: ``planes`` and ``frames`` read points
without calibrating, and need not load the calibration (scipy.stats and the full
method take about a third of a second to import).
"""

from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from ThreePlanesWorkbench.formats.load import read_points


def read_campaign_points(paths, plane_map=None, units=None, pose=None, diagnostics=None,
                         skip_unmapped=False, progress=None):
    """The :class:`~ThreePlanesWorkbench.core.points.Measurements` of ``paths`` (files or
    folders), labels mapped to alpha/beta/gamma (``skip_unmapped``: leave out, with a
    diagnostic, the plane features the map does not name instead of refusing them).

    ``plane_map`` is the text ``alpha=LABEL,beta=LABEL,gamma=LABEL`` (None: the
    labels are the plane names); ``units``, ``pose`` and ``progress`` as
    ``formats.load.read_points``.
    """
    return read_points(paths, parse_plane_map(plane_map), units=units, pose=pose,
                       diagnostics=diagnostics, skip_unmapped=skip_unmapped,
                       progress=progress)
