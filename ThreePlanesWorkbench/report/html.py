"""The calibration report: Table I, Table II and Figures 4-10 in one HTML page.

:func:`write_report` writes ``report.html`` and the seven PNG plots into a
folder; :func:`text_tables` gives the two tables as terminal text. All
inputs are engine results (no FreeCAD here); units as in
:mod:`ThreePlanesWorkbench.report.tables`.
"""

import datetime
import html
import os
from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.formats.atomic import write_text_atomic
from ThreePlanesWorkbench.report.plots import (FIGURES, PATTERN_FIGURE, plot_model_pattern,
                                               plot_pose_errors)
from ThreePlanesWorkbench.report.tables import (format_text_table, table_one_cells,
                                                table_one_rows, table_two_cells,
                                                table_two_rows)


@dataclass
class ReportData:
    """What a report shows.

    Attributes
    ----------
    nominal, identified : RobotParameters
        Parameters before and after calibration.
    errors_before, errors_after : array (K, 6)
        Verification pose errors (reached - desired) in micrometres and
        arc-minutes, with the nominal and with the identified parameters
        driving the robot to the same desired poses.
    std : array (60,), optional
        Standard deviations of the identified parameters.
    truth : RobotParameters, optional
        The true geometry when known (a digital twin).
    pose_numbers : array (K,), optional
        Labels of the verification poses.
    title : str
    method : str
        Identification method (e.g. ``full``, ``seed``).
    summary : dict
        Further figures to list, ``{label: text}`` (identifiability, residuals...).
    table_one_links : list of int, optional
        Links shown in Table I (all six by default; the paper shows link 4).
    pose_label : str
        What the poses of the errors are (the plots' x axis).
    adequacy : dict, optional
        The calibration's ``statistics["adequacy"]`` (engine/identify/adequacy.py): its
        verdict goes to the summary, its residual pattern to a figure.
    """

    nominal: object
    identified: object
    errors_before: np.ndarray
    errors_after: np.ndarray
    std: np.ndarray = None
    truth: object = None
    pose_numbers: np.ndarray = None
    title: str = "ThreePlanes calibration report"
    method: str = ""
    summary: dict = field(default_factory=dict)
    table_one_links: list = None
    pose_label: str = "verification pose"
    adequacy: dict = None

    def table_one(self):
        return table_one_cells(table_one_rows(self.nominal, self.identified, self.std,
                                              self.truth, self.table_one_links))

    def table_two(self):
        return table_two_cells(table_two_rows(self.errors_before, self.errors_after))


def table_two_caption(data):
    """Table II's caption; it says when the errors are the fit at the calibration
    poses (in-sample: they look good even when too few poses were measured)."""
    if data.pose_label == "calibration pose":
        return ("Table II. RMS of the pose errors at the calibration poses (um, arc-minutes; "
                "the fit, in-sample, not a verification)")
    return "Table II. RMS of the pose errors (um, arc-minutes)"


def text_tables(data):
    """Table I and Table II as plain text, as printed on the terminal."""
    one = format_text_table(data.table_one(), "Table I. Nominal and identified parameters "
                                              "(mm; u unitless)")
    two = format_text_table(data.table_two(), table_two_caption(data))
    return f"{one}\n\n{two}\n"


def write_report(folder, data, name="report.html"):
    """Write the plots and the HTML page into ``folder``; return the page's path."""
    os.makedirs(folder, exist_ok=True)
    plots = plot_pose_errors(data.errors_before, data.errors_after, folder, data.pose_numbers,
                             pose_label=data.pose_label)
    images = [(os.path.basename(plots[f]), title) for f, title, _, _ in FIGURES]
    if data.adequacy and data.adequacy.get("pattern"):
        plot_model_pattern(data.adequacy["pattern"], os.path.join(folder, PATTERN_FIGURE[0]))
        images.append(PATTERN_FIGURE)
    page = _page(data, images)
    path = os.path.join(folder, name)
    write_text_atomic(path, page)
    return path


def _html_table(cells, caption):
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cells[0])
    body = "\n".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
                     for row in cells[1:])
    return (f"<table>\n<caption>{html.escape(caption)}</caption>\n<thead><tr>{head}</tr></thead>"
            f"\n<tbody>\n{body}\n</tbody>\n</table>")


def _page(data, images):
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    summary = dict(data.summary)
    if data.adequacy and data.adequacy.get("noise_um") is not None:
        a = data.adequacy
        verdict = "fits"
        if not a["fits"]:
            verdict = "does not fit; likely " + ("; ".join(
                f"{c['kind']} ({c['share_of_excess']:.0%} of the excess: "
                f"{', '.join(c['terms'])})" for c in a.get("causes", [])) or "unknown")
        summary["model adequacy"] = (f"residual sigma {a['sigma_um']:.3g} um against the "
                                     f"CMM's {a['noise_um']:.3g} um ({a['noise_source']}): "
                                     f"{verdict}")
    if data.method:
        summary = {"identification method": data.method, **summary}
    summary.setdefault(f"{data.pose_label}s", str(np.asarray(data.errors_after).reshape(-1, 6)
                                                  .shape[0]))
    items = "\n".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>"
                      for k, v in summary.items())
    figures = "\n".join(
        f'<figure><img src="{html.escape(src)}" alt="{html.escape(title)}">'
        f"<figcaption>{html.escape(title)}</figcaption></figure>" for src, title in images)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{html.escape(data.title)}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
caption {{ font-weight: bold; text-align: left; padding: 0.3em 0; }}
th, td {{ border: 1px solid #bbb; padding: 0.2em 0.6em; }}
td {{ text-align: right; font-variant-numeric: tabular-nums; }}
figure {{ display: inline-block; margin: 0.5em; }}
figcaption {{ font-size: 0.9em; text-align: center; }}
</style>
</head>
<body>
<h1>{html.escape(data.title)}</h1>
<p>Written {stamp}. Parameters in mm; pose errors in micrometres and
arc-minutes. Pose errors are reached minus desired, the pose x, y, z, phi, theta, psi
of the platform frame in the base frame (R = Rz(phi) Ry(theta) Rx(psi)).</p>
<table>
<caption>Summary</caption>
{items}
</table>
{_html_table(data.table_two(), table_two_caption(data))}
{_html_table(data.table_one(), "Table I. Nominal and identified parameters (mm; u unitless)")}
<h2>Pose errors (Figures 4-10)</h2>
{figures}
</body>
</html>
"""
