"""The JSON stores of the workbench's objects in words: the read-only summaries the proxies keep.

Each function takes a ``...Json`` property's text and returns the lines of its
summary property (``_Proxy.summaries`` in :mod:`.objects`): the parameters per
link (mm), the fit's residual statistics (um, arc-minutes) and the probe points
left out. Text that does not parse gives a line saying so, never an error.
"""

import json

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.usecases.pose_rms_words import pose_rms_words


def _json(text, default):
    try:
        return json.loads(text) if text else default
    except ValueError:
        return default


def _numbers(values, places):
    return ", ".join(f"{float(v):.{places}f}" for v in values)


def parameter_lines(text):
    """The SPEC parameters JSON ``text`` in words, a line per link: P and B (mm, 4
    decimals: 0.1 um), u, l (mm); [] for no text."""
    data = _json(text, None)
    if data is None:
        return [] if not text else ["(the parameters do not parse as JSON)"]
    try:
        params = RobotParameters.from_dict(data, validate=False)
    except (InputError, KeyError, TypeError, ValueError) as exc:
        return [f"(the parameters do not parse: {exc})"]
    return [f"link {i + 1}: P ({_numbers(params.P[i], 4)}) mm, B ({_numbers(params.B[i], 4)}) "
            f"mm, u ({_numbers(params.u[i], 6)}), l {params.l[i]:.4f} mm"
            for i in range(len(params.l))]


def statistics_lines(text):
    """The fit's residual statistics (JSON ``text``) in words: the points used, the
    residuals and the CMM noise they show (full method), or the poses' fit and each
    link's (seed)."""
    stats = _json(text, {})
    lines = []
    if "points" in stats:
        lines.append(f"probe points used: {stats.get('points_used')} of {stats['points']}")
    for key, words in (("residual_rms_um", "residual RMS"), ("residual_max_um", "largest residual"),
                       ("sigma_um", "noise estimated (sigma)")):
        if isinstance(stats.get(key), (int, float)):
            lines.append(f"{words}: {stats[key]:.3g} um")
    if isinstance(stats.get("poses"), int):
        lines.append(f"poses fitted: {stats['poses']}"
                     + (f" ({stats['home_measurements']} at home)"
                        if isinstance(stats.get("home_measurements"), int) else ""))
    fit = stats.get("pose_fit")
    if isinstance(fit, dict) and isinstance(fit.get("rms"), dict):
        rms = fit["rms"]
        # A saved document's spelling: "arcmin", not "'".
        lines.append("pose fit RMS: " + pose_rms_words(rms, angle_unit="arcmin"))
    links = stats.get("links")
    for link in links if isinstance(links, list) else []:
        if isinstance(link, dict) and "link" in link:
            state = "converged" if link.get("converged") else "NOT converged"
            lines.append(f"link {link['link']}: {state} after {link.get('evaluations')} "
                         f"evaluations")
    return lines


def outlier_lines(text):
    """The probe points left out as mis-touched (JSON ``text``), a line each; "none"."""
    points = _json(text, [])
    if not points:
        return ["none"]
    lines = []
    for p in points:
        if isinstance(p, dict):
            where = f"{p.get('file')}:{p.get('line')}" if p.get("file") else ""
            residual = p.get("residual_um")
            lines.append(f"pose {p.get('pose')} {p.get('plane')} point {p.get('index')}"
                         + (f", {residual:.3g} um off" if isinstance(residual, float) else "")
                         + (f" ({where})" if where else ""))
        else:
            lines.append(str(p))
    return lines
