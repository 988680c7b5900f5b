"""Per-pose error plots in the layout of the paper's Figures 4-10 (matplotlib, Agg canvas).

Errors are ``(K, 6)`` arrays, reached minus desired pose, ``x, y, z`` in
micrometres and ``phi, theta, psi`` in arc-minutes (as
``engine.verify.verification.pose_errors`` gives them), plotted against the
verification pose number.

- Fig. 4 / 5: position errors along x, y, z before / after calibration
- Fig. 6 / 7: angle errors phi, theta, psi before / after
- Fig. 8 / 9 / 10: x, y and phi, before and after on one plot

and the model adequacy's residual pattern (:func:`plot_model_pattern`): per
motor, the apparent motor errors of the calibration poses against the
motor's displacement, coloured by the direction of its last motion, and the
poses' apparent translation errors against time.
"""

import io
import os

# Figures are made on their own Agg canvas, not through pyplot: no display is needed, and
# the process-wide backend (FreeCAD's GUI, the user's own plots) is left alone.
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
import numpy as np

from ThreePlanesWorkbench.formats.atomic import write_bytes_atomic
from ThreePlanesWorkbench.report.tables import POSE_VARIABLES, REPORT_UNITS

#: (file name, title, variable indices, which error sets)
FIGURES = (
    ("fig04_position_before.png", "Fig. 4  Position errors before calibration", (0, 1, 2),
     ("before",)),
    ("fig05_position_after.png", "Fig. 5  Position errors after calibration", (0, 1, 2),
     ("after",)),
    ("fig06_angles_before.png", "Fig. 6  Angle errors before calibration", (3, 4, 5),
     ("before",)),
    ("fig07_angles_after.png", "Fig. 7  Angle errors after calibration", (3, 4, 5),
     ("after",)),
    ("fig08_x_before_after.png", "Fig. 8  Errors along X before and after calibration", (0,),
     ("before", "after")),
    ("fig09_y_before_after.png", "Fig. 9  Errors along Y before and after calibration", (1,),
     ("before", "after")),
    ("fig10_phi_before_after.png", "Fig. 10  Errors of phi before and after calibration", (3,),
     ("before", "after")),
)

_MARKERS = {"x": "o", "y": "s", "z": "^", "phi": "o", "theta": "s", "psi": "^"}
_STYLE = {"before": dict(color="tab:red", linestyle="--"),
          "after": dict(color="tab:blue", linestyle="-")}


def plot_pose_errors(errors_before, errors_after, folder, pose_numbers=None, dpi=100,
                     pose_label="verification pose"):
    """Write the seven figures as PNG files into ``folder``; return ``{file name: path}``.

    ``pose_numbers`` label the x axis (1..K by default), ``pose_label`` names
    it. Each file is written atomically (a temporary file renamed), so a
    failed run leaves no broken PNG.
    """
    written = {}
    for spec in FIGURES:
        fig = make_figure(spec, errors_before, errors_after, pose_numbers, dpi, pose_label)
        path = os.path.join(folder, spec[0])
        _save_atomic(fig, path)
        written[spec[0]] = path
    return written


def make_figure(spec, errors_before, errors_after, pose_numbers=None, dpi=100,
                pose_label="verification pose"):
    """The matplotlib Figure of one entry of :data:`FIGURES` (on an Agg canvas; no pyplot)."""
    name, title, columns, which = spec
    before = np.asarray(errors_before, dtype=float).reshape(-1, 6)
    after = np.asarray(errors_after, dtype=float).reshape(-1, 6)
    if before.shape != after.shape:
        raise ValueError(f"before {before.shape} and after {after.shape} errors differ in shape")
    poses = np.arange(1, before.shape[0] + 1) if pose_numbers is None else np.asarray(
        pose_numbers)
    sets = {"before": before, "after": after}
    fig = Figure(figsize=(6.4, 3.6), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for label in which:
        for c in columns:
            variable = POSE_VARIABLES[c]
            style = dict(_STYLE[label]) if len(which) > 1 else {"linestyle": "-"}
            text = f"{variable} {label}" if len(which) > 1 else variable
            ax.plot(poses, sets[label][:, c], marker=_MARKERS[variable], markersize=4,
                    linewidth=1, label=text, **style)
    unit = REPORT_UNITS[columns[0]]
    ax.axhline(0.0, color="0.6", linewidth=0.8)
    ax.set_xlabel(pose_label)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("error (um)" if unit == "um" else "error (arc-minutes)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def _save_atomic(fig, path):
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    write_bytes_atomic(path, buffer.getvalue())


#: File and title of the residual pattern figure (engine/identify/adequacy.py's ``pattern``).
PATTERN_FIGURE = ("fig11_model_pattern.png",
                  "Residual pattern: apparent motor errors against displacement and direction "
                  "(a slope: scale; a gap between the colours: backlash; a wave: lead error), "
                  "and the poses' errors against time (a trend: drift)")


def make_pattern_figure(pattern, dpi=100, title=None):
    """The matplotlib Figure of a calibration's residual pattern.

    ``pattern`` is ``statistics["adequacy"]["pattern"]``: ``apparent_motor_error_um``
    (K, 6), ``commands_mm`` (K, 6), ``last_motion_positive`` (K, 6), ``time`` (K,) and
    ``twist_um_urad`` (K, 6) (NaN or None where a pose has too few points).
    """
    error = np.asarray(pattern["apparent_motor_error_um"], dtype=float)
    commands = np.asarray(pattern["commands_mm"], dtype=float)
    up = np.asarray(pattern["last_motion_positive"], dtype=float) > 0.5
    time = np.asarray(pattern["time"], dtype=float)
    twist = np.asarray(pattern["twist_um_urad"], dtype=float)
    fig = Figure(figsize=(10.0, 5.2), dpi=dpi)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 4)
    for i in range(6):
        ax = axes.flat[i]
        for mask, colour, label in ((up[:, i], "tab:red", "last move +"),
                                    (~up[:, i], "tab:blue", "last move -")):
            ax.plot(commands[mask, i], error[mask, i], "o", markersize=3, color=colour,
                    label=label)
        ax.axhline(0.0, color="0.6", linewidth=0.8)
        ax.set_title(f"motor {i + 1}", fontsize=9)
        ax.set_xlabel("displacement (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
        if i % 4 == 0:
            ax.set_ylabel("apparent error (um)", fontsize=8)
    axes.flat[0].legend(fontsize=7, loc="best")
    ax = axes.flat[6]
    for c, name in enumerate("xyz"):
        ax.plot(time, twist[:, c], marker=_MARKERS[name], markersize=3, linewidth=0.8,
                label=name)
    ax.axhline(0.0, color="0.6", linewidth=0.8)
    ax.set_title("pose error against time", fontsize=9)
    ax.set_xlabel("time (first to last row)", fontsize=8)
    ax.set_ylabel("translation (um)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    axes.flat[7].axis("off")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_model_pattern(pattern, path, dpi=100, title=None):
    """Write :func:`make_pattern_figure` as a PNG at ``path`` (atomically); return ``path``."""
    _save_atomic(make_pattern_figure(pattern, dpi, title), path)
    return path
