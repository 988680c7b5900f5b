"""What the results view shows of a calibration: Table I with units, Table II, the figures, and
the identifiability report in plain words with the poses that would help.

:func:`results_content` takes a calibration's numbers (as computed, or as read
back from a saved Result: nothing here needs the calibration's objects) and
returns a :class:`ResultsContent` of texts and tables the GUI only lays out;
:func:`calibration_content` those of a calibration just run, not kept yet.

- Table I: per parameter its symbol (the paper's ``P4x``), what it is, its unit,
  nominal, identified, identified - nominal and the standard deviation. The joint
  centres P (on the platform, in {p}) and B (on the carriage at home, in {b}) and
  the link length l are in mm, the track direction u is a unit vector (its
  components have no unit).
- Table II: RMS pose errors before and after, in the units asked for (the report's
  are um and arc-minutes).
- The identifiability report: what the poses cannot determine, in words
  (:mod:`.identifiability_words`), and the single motions from home that would help
  most (``engine.plan.pose_advice``, worked out here on the full method's Jacobian of
  the poses measured, at the nominal geometry: the design the robot is driven by,
  sound even when an ill-determined fit is far off).
"""

import io
import math
from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.units import (REPORT_ANGLE_UNIT, REPORT_LENGTH_UNIT,
                                            factors_from_report_units)
from ThreePlanesWorkbench.engine.plan.pose_advice import advise_poses
from ThreePlanesWorkbench.report.plots import (FIGURES, PATTERN_FIGURE, make_figure,
                                               make_pattern_figure)
from ThreePlanesWorkbench.report.tables import (PARAMETER_UNITS, parameter_meaning,
                                                table_one_rows, table_two_rows,
                                                worst_rms_text)
from ThreePlanesWorkbench.usecases.identifiability_words import identifiability_paragraphs

#: Table I's columns in the results view.
TABLE_ONE_HEADER = ("parameter", "what it is", "unit", "nominal", "identified",
                    "identified - nominal", "std")
#: Resolution of the figures (dots per inch): the report's 6.4 x 3.6 inch figures at
#: 150 dpi are 960 x 540 pixels, enough to read enlarged and to print.
FIGURE_DPI = 150

@dataclass
class Figure:
    """One figure: ``name`` (its PNG file name), ``title``, and ``render(dpi)`` -> PNG bytes."""

    name: str
    title: str
    render: object

    def png(self, dpi=FIGURE_DPI):
        return self.render(dpi)


@dataclass
class ResultsContent:
    """What the results view shows (texts and cells, header first)."""

    title: str
    summary: str
    table_one: list
    table_two: list
    table_two_note: str
    figures: list = field(default_factory=list)
    identifiability: list = field(default_factory=list)   # paragraphs of plain text
    advice: object = None                                 # engine.plan.pose_advice.PoseAdvice
    warnings: list = field(default_factory=list)          # what the calibration warned of
    #: Table II of each verification of this calibration: (title, note, cells)
    verification_tables: list = field(default_factory=list)

    def identifiability_text(self):
        return "\n\n".join(self.identifiability)


def results_content(title, nominal, identified, std, before, after, pose_numbers,
                    pose_label, identifiability=None, statistics=None, h=None,
                    length_unit=REPORT_LENGTH_UNIT, angle_unit=REPORT_ANGLE_UNIT,
                    missing_h_reason=None, warnings=(), verifications=()):
    """The :class:`ResultsContent` of one calibration.

    ``nominal``, ``identified``: RobotParameters; ``std`` (60,) mm / unit-free; ``before``,
    ``after`` (K, 6) pose errors in um and arc-minutes at ``pose_numbers``, poses
    called ``pose_label``; ``identifiability``, ``statistics``: the calibration's dicts
    (``CalibrationResult``, or the Result's JSON); ``h`` (K, 6) mm: the motor
    displacements of the poses the calibration used, for the poses that would help
    (None: not worked out, ``missing_h_reason`` says why). ``length_unit``,
    ``angle_unit``: (name, factor from mm / from degrees) of Table II; ``warnings``: the
    texts of what the calibration warned of; ``verifications``: ``(title, before, after)``
    of each verification of these parameters (errors as ``before``, ``after``).
    """
    identifiability = identifiability or {}
    statistics = statistics or {}
    before = np.asarray(before, dtype=float).reshape(-1, 6)
    after = np.asarray(after, dtype=float).reshape(-1, 6)
    advice = None
    if h is not None and len(np.atleast_2d(h)):
        try:
            # At the nominal: the design the robot is driven by, and sound when the
            # identified geometry is not (an ill-determined fit may be off by centimetres).
            advice = advise_poses(nominal, h)
        except (ValueError, np.linalg.LinAlgError) as error:
            # e.g. the identified geometry reaches none of the candidates, or the poses
            # measured (UnreachablePoseError, InputError are ValueErrors): the rest stands.
            missing_h_reason = f"the analysis failed on these poses ({error})"
    in_sample = pose_label == "calibration pose"
    figures = [Figure(spec[0], spec[1],
                      _renderer(make_figure, spec, before, after, list(pose_numbers),
                                pose_label=pose_label)) for spec in FIGURES]
    pattern = (statistics.get("adequacy") or {}).get("pattern")
    if pattern:
        figures.append(Figure(PATTERN_FIGURE[0], PATTERN_FIGURE[1],
                              _renderer(make_pattern_figure, pattern)))
    count = 0 if h is None else len(np.atleast_2d(h))
    return ResultsContent(
        title=title,
        summary=worst_rms_text(before, after, "calibration poses (in-sample fit)" if in_sample
                               else "verification poses", length_unit, angle_unit),
        table_one=table_one_view_cells(nominal, identified, std)
        + model_term_cells(statistics.get("model")),
        table_two=table_two_view_cells(before, after, in_sample, length_unit, angle_unit),
        table_two_note=(IN_SAMPLE_NOTE if in_sample else VERIFICATION_NOTE),
        figures=figures,
        identifiability=identifiability_paragraphs(identifiability, advice, count,
                                                   missing_h_reason, std),
        advice=advice, warnings=[str(w) for w in warnings],
        verification_tables=[
            (name, VERIFICATION_NOTE, table_two_view_cells(
                np.asarray(b, dtype=float).reshape(-1, 6),
                np.asarray(a, dtype=float).reshape(-1, 6), False, length_unit, angle_unit))
            for name, b, a in verifications])


def calibration_content(title, nominal, calibration, errors, length_unit, angle_unit,
                        warnings=()):
    """The :class:`ResultsContent` of a calibration not kept yet (the Calibrate panel's):
    ``calibration`` a ``CalibrationResult``, ``errors`` its ``calibration_pose_errors``,
    ``length_unit``, ``angle_unit`` (name, factor from mm / from degrees) those Table II
    is shown in, ``warnings`` the texts of its diagnostics."""
    return results_content(title=title, nominal=nominal, identified=calibration.params,
                           std=calibration.std, before=errors["before"],
                           after=errors["after"], pose_numbers=errors["pose_numbers"],
                           pose_label="calibration pose",
                           identifiability=calibration.identifiability,
                           statistics=calibration.statistics, h=calibration.h,
                           length_unit=length_unit, angle_unit=angle_unit,
                           warnings=warnings)


IN_SAMPLE_NOTE = ("Fit at the calibration poses (in-sample), not a verification: RMS of "
                  "measured minus predicted pose at the poses the parameters were fitted to "
                  "(pre: nominal, post: identified). It looks good even when the calibration "
                  "is poor; only poses left out of the fit (Verify) show the accuracy reached.")
VERIFICATION_NOTE = ("RMS over the verification poses (not used in the fit) of reached minus "
                     "desired pose, driven with the nominal (pre) and the identified (post) "
                     "parameters.")


def _renderer(function, *args, **kwargs):
    def render(dpi):
        fig = function(*args, dpi=dpi, **kwargs)
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png")
        return buffer.getvalue()
    return render


# -- tables ---------------------------------------------------------------------------
def table_one_view_cells(nominal, identified, std=None):
    """Table I of all six links as strings, :data:`TABLE_ONE_HEADER` first.

    Lengths to 4 decimals of a mm (nominal, identified) and 5 (difference, std: 10 nm);
    the unit-free track components to 6 decimals (a microradian of the direction).
    """
    cells = [list(TABLE_ONE_HEADER)]
    for link, name, nom, ident, sd, _truth in table_one_rows(nominal, identified, std):
        unit = PARAMETER_UNITS[name]
        wide, fine = (4, 5) if unit == "mm" else (6, 6)
        cells.append([f"{name[0]}{link}{name[1:]}", parameter_meaning(name, link), unit,
                      _fixed(nom, wide), _fixed(ident, wide), _fixed(ident - nom, fine, True),
                      "" if sd is None or not math.isfinite(sd) else _fixed(sd, fine)])
    return cells


def model_term_cells(summary):
    """Table I's rows of the terms beyond the geometry (``statistics["model"]`` of a drive or
    compliance calibration, ``engine.identify.models.term_results``), in their
    units; the nominal has none of them, so nominal is 0 and identified - nominal the value
    (the centre of mass has no nominal); a term the data did not show is "fixed at 0". No
    rows without such terms."""
    summary = summary or {}
    rows = []

    def add(symbol, words, unit, values, stds, nominal=0.0):
        for i, value in enumerate(values):
            sd = stds[i] if stds is not None and i < len(stds) else None
            rows.append([symbol(i), words(i), unit,
                         "" if nominal is None else _fixed(nominal, 3),
                         _fixed(value, 3), "" if nominal is None else _fixed(value - nominal,
                                                                             3, True),
                         "" if sd is None or not math.isfinite(sd) else
                         "fixed at 0" if sd == 0 and value == 0 else _fixed(sd, 3)])
    drive = summary.get("drive")
    if drive:
        add(lambda i: f"scale{i + 1}", lambda i: f"motor {i + 1} scale error", "ppm",
            drive.get("scale_ppm", []), drive.get("scale_std_ppm"))
        for kind in ("sin", "cos"):
            values = drive.get(f"lead_{kind}_um", [])
            stds = drive.get(f"lead_{kind}_std_um") or [None] * len(values)
            for i, (harmonics, sd) in enumerate(zip(values, stds)):
                harmonics = np.atleast_1d(harmonics)
                sd = np.atleast_1d(sd) if sd is not None else [None] * len(harmonics)
                add(lambda k, i=i: f"lead{i + 1}{kind}{k + 1}",
                    lambda k, i=i: f"motor {i + 1} lead error, {kind}e {k + 1}x per turn"
                    if kind == "sin" else f"motor {i + 1} lead error, cosine {k + 1}x per turn",
                    "um", list(harmonics), list(sd))
        add(lambda i: f"backlash{i + 1}", lambda i: f"motor {i + 1} backlash", "um",
            drive.get("backlash_um", []), drive.get("backlash_std_um"))
    compliance = summary.get("compliance")
    if compliance:
        add(lambda i: f"kappa{i + 1}", lambda i: f"link {i + 1} shortening under the load",
            "um", compliance.get("kappa_um", []), compliance.get("kappa_std_um"))
        add(lambda i: f"com{'xyz'[i]}", lambda i: f"load's centre of mass, {'XYZ'[i]} in {{p}}",
            "mm", compliance.get("centre_of_mass_mm", []),
            compliance.get("centre_of_mass_std_mm"), nominal=None)
    return rows


def table_two_view_cells(before, after, in_sample, length_unit=REPORT_LENGTH_UNIT,
                         angle_unit=REPORT_ANGLE_UNIT):
    """Table II as strings: variable, unit, pre, post (and post - pre)."""
    cells = [["pose variable", "unit", "pre-calibration",
              "post-calibration (fit)" if in_sample else "post-calibration", "post - pre"]]
    length_scale, angle_scale = factors_from_report_units(length_unit, angle_unit)
    for name, unit, b, a in table_two_rows(before, after):
        # report units are um and arc-minutes; shown in the units asked for
        scale = length_scale if unit == "um" else angle_scale
        shown = length_unit[0] if unit == "um" else angle_unit[0]
        cells.append([name, shown, f"{b * scale:.4f}", f"{a * scale:.4f}",
                      _fixed((a - b) * scale, 4, True)])
    return cells


def _fixed(value, decimals, sign=False):
    text = f"{value:+.{decimals}f}" if sign else f"{value:.{decimals}f}"
    if float(text) == 0.0:  # no "-0.0000"
        text = f"{0.0:+.{decimals}f}" if sign else f"{0.0:.{decimals}f}"
    return text


__all__ = ["ResultsContent", "Figure", "results_content", "calibration_content",
           "table_one_view_cells",
           "table_two_view_cells", "model_term_cells", "TABLE_ONE_HEADER", "FIGURE_DPI"]
