"""The robot's geometric parameters (SPEC.md sections 1-2) and their JSON structure.

Link i (0-based here, "link i+1" in messages and files) has

- ``P[i]``  joint centre on the platform, in the platform frame {p}, mm
- ``B[i]``  joint centre on the carriage at h_i = 0, in the base frame {b}, mm
- ``u[i]``  unit direction of the track, in {b}
- ``l[i]``  link length, mm

and the model is ``| bTp . P_i - h_i u_i - B_i | = l_i`` (paper eqn 9).
Optional per-link ``stroke = [h_min, h_max]`` (mm) bounds the motor
displacement; the JSON carries it as an extra key the SPEC allows.

The flat parameter vector (:meth:`RobotParameters.to_vector`) has 60 entries,
ten per link in the order ``Px Py Pz Bx By Bz ux uy uz l``.
"""

import json
from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS, MAX_PLAUSIBLE_MM
from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError, quoted

SCHEMA = "threeplanes/robot-parameters@1"
#: Names of the ten parameters of a link, in vector order.
LINK_PARAMETER_NAMES = ("Px", "Py", "Pz", "Bx", "By", "Bz", "ux", "uy", "uz", "l")
#: Home closure | P_i - B_i | = l_i: warn above this mismatch (mm).
HOME_CLOSURE_WARN_MM = 1e-3
#: ... and refuse the file above this fraction of the link length.
HOME_CLOSURE_ERROR_FRACTION = 0.1
#: |u_i| must be 1 within this (a file rounded to 1e-6 still passes).
UNIT_TOLERANCE = 1e-5


@dataclass
class RobotParameters:
    """Geometry of the six-track parallel robot (arrays of shape (6, 3) / (6,))."""

    P: np.ndarray
    B: np.ndarray
    u: np.ndarray
    l: np.ndarray
    stroke: np.ndarray = None  # (6, 2) [h_min, h_max] in mm, or None when unknown
    extra: dict = field(default_factory=dict)  # further JSON keys, kept on write

    def __post_init__(self):
        self.P = np.array(self.P, dtype=float).reshape(LINKS, 3)
        self.B = np.array(self.B, dtype=float).reshape(LINKS, 3)
        self.u = np.array(self.u, dtype=float).reshape(LINKS, 3)
        self.l = np.array(self.l, dtype=float).reshape(LINKS)
        if self.stroke is not None:
            self.stroke = np.array(self.stroke, dtype=float).reshape(LINKS, 2)

    # -- vector form -------------------------------------------------------
    def to_vector(self):
        """The 60 parameters as one vector, ten per link (see module docstring)."""
        return np.hstack([self.P, self.B, self.u, self.l[:, None]]).ravel()

    @classmethod
    def from_vector(cls, vector, stroke=None, extra=None):
        """Parameters from a 60-vector; ``u`` is taken as given (not normalised)."""
        v = np.asarray(vector, dtype=float).reshape(LINKS, 10)
        return cls(P=v[:, 0:3], B=v[:, 3:6], u=v[:, 6:9], l=v[:, 9],
                   stroke=stroke, extra=dict(extra or {}))

    def copy(self):
        return RobotParameters(self.P.copy(), self.B.copy(), self.u.copy(), self.l.copy(),
                               None if self.stroke is None else self.stroke.copy(),
                               json.loads(json.dumps(self.extra)))

    def home_closure(self):
        """``| P_i - B_i | - l_i`` per link (mm): zero when home (bTp = I) closes."""
        return np.linalg.norm(self.P - self.B, axis=1) - self.l

    # -- validation ----------------------------------------------------------
    def validate(self, source=None, diagnostics=None):
        """Check the geometry; raise :class:`InputError` or tell ``diagnostics``
        (``core.diagnostics``) of a home that closes poorly (see module constants).

        ``source`` names the file in messages.
        """
        diagnostics = collector(diagnostics)
        for name in ("P", "B", "u", "l"):
            values = getattr(self, name)
            if not np.all(np.isfinite(values)):
                link = int(np.argwhere(~np.isfinite(values.reshape(LINKS, -1)))[0][0]) + 1
                raise InputError(f"link {link}: {name} is not a finite number", file=source)
        for name in ("P", "B", "l"):
            values = getattr(self, name).reshape(LINKS, -1)
            beyond = np.argwhere(np.abs(values) > MAX_PLAUSIBLE_MM)
            if len(beyond):
                link, k = beyond[0]
                raise InputError(f"link {link + 1}: {name} = {values[link, k]:.6g} mm is beyond "
                                 f"{MAX_PLAUSIBLE_MM:g} mm, no robot's size (check the units)",
                                 file=source)
        norms = np.linalg.norm(self.u, axis=1)
        for i, n in enumerate(norms):
            if abs(n - 1.0) > UNIT_TOLERANCE:
                raise InputError(f"link {i + 1}: track direction u has length {n:.6g}, "
                                 f"not 1 (tolerance {UNIT_TOLERANCE:g})", file=source)
        for i, length in enumerate(self.l):
            if not length > 0:
                raise InputError(f"link {i + 1}: link length l = {length:g} mm is not positive",
                                 file=source)
        if self.stroke is not None:
            for i, (lo, hi) in enumerate(self.stroke):
                if not (np.isfinite(lo) and np.isfinite(hi) and lo <= 0.0 <= hi):
                    raise InputError(f"link {i + 1}: stroke [{lo:g}, {hi:g}] mm must be finite "
                                     f"and contain the home displacement 0", file=source)
        closure = self.home_closure()
        for i, gap in enumerate(closure):
            if abs(gap) > HOME_CLOSURE_ERROR_FRACTION * self.l[i]:
                raise InputError(f"link {i + 1}: home does not close: |P - B| - l = {gap:.6g} mm "
                                 f"(more than {HOME_CLOSURE_ERROR_FRACTION:.0%} of l)", file=source)
            if abs(gap) > HOME_CLOSURE_WARN_MM:
                diagnostics.warn(f"link {i + 1}: home closes only to {gap * 1000:.1f} um "
                                 f"(|P - B| - l; tolerance {HOME_CLOSURE_WARN_MM * 1000:g} um)", file=source)
        return self

    # -- JSON ------------------------------------------------------------------
    def to_dict(self):
        links = []
        for i in range(LINKS):
            link = {"P": self.P[i].tolist(), "B": self.B[i].tolist(),
                    "u": self.u[i].tolist(), "l": float(self.l[i])}
            if self.stroke is not None:
                link["stroke"] = self.stroke[i].tolist()
            links.append(link)
        data = {"schema": SCHEMA, "units": "mm", "links": links}
        for key, value in self.extra.items():
            data.setdefault(key, value)
        return data

    def to_json(self):
        return json.dumps(self.to_dict(), indent=2) + "\n"

    @classmethod
    def from_dict(cls, data, source=None, validate=True, diagnostics=None):
        """Parameters from the SPEC's JSON structure; unknown keys go to ``extra``."""
        if not isinstance(data, dict):
            raise InputError("robot parameters must be a JSON object", file=source)
        schema = data.get("schema", SCHEMA)
        if schema != SCHEMA:
            raise InputError(f"unknown schema {quoted(schema)} (expected {SCHEMA!r})",
                             file=source)
        units = data.get("units", "mm")
        if units != "mm":
            raise InputError(f"units {quoted(units)} are not supported (use mm)", file=source)
        links = data.get("links")
        if not isinstance(links, list) or len(links) != LINKS:
            count = len(links) if isinstance(links, list) else "no"
            raise InputError(f"expected {LINKS} links, found {count}", file=source)
        arrays = {"P": [], "B": [], "u": [], "l": [], "stroke": []}
        for i, link in enumerate(links):
            if not isinstance(link, dict):
                raise InputError(f"link {i + 1} is not a JSON object", file=source)
            for key, size in (("P", 3), ("B", 3), ("u", 3), ("l", None)):
                if key not in link:
                    raise InputError(f"link {i + 1}: missing {key!r}", file=source)
                arrays[key].append(_numbers(link[key], size, f"link {i + 1}: {key}", source))
            if "stroke" in link:
                arrays["stroke"].append(_numbers(link["stroke"], 2, f"link {i + 1}: stroke",
                                                 source))
        if arrays["stroke"] and len(arrays["stroke"]) != LINKS:
            raise InputError("stroke is given for some links but not all", file=source)
        extra = {k: v for k, v in data.items() if k not in ("schema", "units", "links")}
        params = cls(arrays["P"], arrays["B"], arrays["u"], arrays["l"],
                     stroke=arrays["stroke"] or None, extra=extra)
        return params.validate(source, diagnostics) if validate else params


def _numbers(value, size, what, source):
    """A float or a list of ``size`` floats from JSON, or an InputError."""
    if size is None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{what} must be a number, not {quoted(value)}", file=source)
        return float(value)
    if not isinstance(value, list) or len(value) != size or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise InputError(f"{what} must be a list of {size} numbers, not {quoted(value)}",
                         file=source)
    return [float(v) for v in value]


def link_parameter_labels():
    """Human labels of the 60-vector entries: ``'link 1 Px'`` ... ``'link 6 l'``."""
    return [f"link {i + 1} {name}" for i in range(LINKS) for name in LINK_PARAMETER_NAMES]


__all__ = ["RobotParameters", "SCHEMA", "LINK_PARAMETER_NAMES", "link_parameter_labels"]
