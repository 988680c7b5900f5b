"""What a calibration returns: the identified parameters with their uncertainty and the fit's figures.

:class:`CalibrationResult` is the one result type of both methods
(``identify.full.identify_full`` and ``identify.seed.identify_seed``
through ``calibration.calibrate``); :meth:`CalibrationResult.to_dict` is the
SPEC's parameters JSON plus the fit's figures, JSON-ready (NaN and inf become null).
"""

from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.robot.params import LINK_PARAMETER_NAMES, RobotParameters


@dataclass
class CalibrationResult:
    """Outcome of a calibration.

    Attributes
    ----------
    params : RobotParameters
        Identified geometry.
    std : ndarray (60,)
        Standard deviation of every parameter (vector order of
        ``RobotParameters.to_vector``), mm and unitless for u; NaN where the
        method cannot tell.
    method : str
        ``"full"`` or ``"seed"``.
    poses : list of int
        Pose numbers used, in the order of ``h`` and ``measured_poses``.
    h : ndarray (K, 6)
        Their motor displacements, mm.
    measured_poses : ndarray (K, 4, 4)
        bTp(k) measured by the three-planes method (eqn 6).
    measured_in_base : ndarray (K, 4, 4) or None
        The same measured platform frames in the base frame the method
        estimated: inverse(mTb) . mTp(k) for the full method, which estimates
        the CMM-to-base transform mTb from all poses, so that these poses do
        not carry the home measurement's own noise (eqn 6 puts it into every
        bTp(k)). None for the seed method, whose base frame is the measured home.
    statistics : dict
        JSON-ready figures of the fit (residuals, counts, per-link details).
    identifiability : dict
        JSON-ready rank / condition figures of the identification Jacobian.
    outliers : list of dict
        Probe points the method detected as mis-touched (pose, plane, index,
        file, line, residual_um), empty when the method does not look.
    details : object
        The method's own result object, for callers who need more.
    diagnostics : core.diagnostics.Diagnostics
        What the calibration found odd but not wrong, in the order found.
    """

    params: RobotParameters
    std: np.ndarray
    method: str
    poses: list
    h: np.ndarray
    measured_poses: np.ndarray
    statistics: dict = field(default_factory=dict)
    identifiability: dict = field(default_factory=dict)
    outliers: list = field(default_factory=list)
    details: object = None
    measured_in_base: np.ndarray = None
    diagnostics: list = field(default_factory=list)

    def std_dict(self):
        """The deviations in the JSON layout of the parameters: ``{"links": [{P, B, u, l}]}``."""
        s = np.asarray(self.std, dtype=float).reshape(LINKS, len(LINK_PARAMETER_NAMES))
        return {"links": [{"P": _floats(s[i, 0:3]), "B": _floats(s[i, 3:6]),
                           "u": _floats(s[i, 6:9]), "l": _float(s[i, 9])}
                          for i in range(LINKS)]}

    def to_dict(self):
        """The SPEC's parameters JSON plus ``method``, ``std``, ``statistics``,
        ``identifiability`` and ``outliers``."""
        data = self.params.to_dict()
        data.update({"method": self.method, "std": self.std_dict(),
                     "statistics": _jsonable(self.statistics),
                     "identifiability": _jsonable(self.identifiability),
                     "outliers": _jsonable(self.outliers)})
        return data


def _float(v):
    v = float(v)
    return v if np.isfinite(v) else None


def _floats(values):
    return [_float(v) for v in values]


def _jsonable(value):
    """numpy scalars/arrays to Python numbers/lists (NaN and inf become null)."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "biu" or (value.dtype.kind == "f" and np.isfinite(value).all()):
            # Python bools, ints and floats already: the per-pose arrays of 10,000 poses
            # are 300,000 numbers, too many to look at one by one.
            return value.tolist()
        return _jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _float(value)
    return value
