"""What the results view shows of a calibration: Table I with units, Table II, the figures, and
the identifiability report in plain words with the poses that would help.

:func:`results_content` takes a calibration's numbers (as computed, or as read
back from a saved Result: nothing here needs the calibration's objects) and
returns a :class:`ResultsContent` of texts and tables the GUI only lays out.

- Table I: per parameter its symbol (the paper's ``P4x``), what it is, its unit,
  nominal, identified, identified - nominal and the standard deviation. The joint
  centres P (on the platform, in {p}) and B (on the carriage at home, in {b}) and
  the link length l are in mm, the track direction u is a unit vector (its
  components have no unit).
- Table II: RMS pose errors before and after, in the units asked for (the report's
  are um and arc-minutes).
- The identifiability report: what the poses cannot determine, in words, and the
  single motions from home that would help most (``engine.plan.pose_advice``, on the
  full method's Jacobian of the poses measured, at the nominal geometry: the design the
  robot is driven by, sound even when an ill-determined fit is far off).
"""

import io
import math
from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.engine.identify.identifiability import (EQUATIONS_PER_POSE, WEAK_RTOL,
                                                                  more_poses_needed)
from ThreePlanesWorkbench.engine.plan.pose_advice import advise_poses
from ThreePlanesWorkbench.report.plots import (FIGURES, PATTERN_FIGURE, make_figure,
                                               make_pattern_figure)
from ThreePlanesWorkbench.report.tables import (LINK_PARAMETER_NAMES, PARAMETER_UNITS,
                                                parameter_meaning,
                                                table_one_rows, table_two_rows,
                                                worst_rms_text)

#: Table I's columns in the results view.
TABLE_ONE_HEADER = ("parameter", "what it is", "unit", "nominal", "identified",
                    "identified - nominal", "std")
#: Resolution of the figures (dots per inch): the report's 6.4 x 3.6 inch figures at
#: 150 dpi are 960 x 540 pixels, enough to read enlarged and to print.
FIGURE_DPI = 150
#: Undetermined combinations named one by one before "and N more".
NAMED_COMBINATIONS = 8
#: Candidate motions listed as helping (the best ones).
HELPING_POSES = 3

_COORDINATE = {"x": "X", "y": "Y", "z": "Z"}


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
                    length_unit=("um", 1000.0), angle_unit=("arcmin", 60.0),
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


def table_two_view_cells(before, after, in_sample, length_unit=("um", 1000.0),
                         angle_unit=("arcmin", 60.0)):
    """Table II as strings: variable, unit, pre, post (and post - pre)."""
    cells = [["pose variable", "unit", "pre-calibration",
              "post-calibration (fit)" if in_sample else "post-calibration", "post - pre"]]
    for name, unit, b, a in table_two_rows(before, after):
        # report units are um and arc-minutes; shown in the units asked for
        scale = length_unit[1] / 1000.0 if unit == "um" else angle_unit[1] / 60.0
        shown = length_unit[0] if unit == "um" else angle_unit[0]
        cells.append([name, shown, f"{b * scale:.4f}", f"{a * scale:.4f}",
                      _fixed((a - b) * scale, 4, True)])
    return cells


def _fixed(value, decimals, sign=False):
    text = f"{value:+.{decimals}f}" if sign else f"{value:.{decimals}f}"
    if float(text) == 0.0:  # no "-0.0000"
        text = f"{0.0:+.{decimals}f}" if sign else f"{0.0:.{decimals}f}"
    return text


# -- identifiability in words -------------------------------------------------------------
def unknown_words(label):
    """An unknown of the full method (``identify.unknowns.unknown_labels``) in words."""
    if label.startswith("link "):
        head, name = label.rsplit(" ", 1)
        link = head.split()[1]
        letter, axis = name.split("_")
        axis = _COORDINATE.get(axis, axis)
        if letter == "P":
            return f"link {link}'s platform joint ({axis})"
        if letter == "B":
            return f"link {link}'s carriage joint at home ({axis})"
        return f"the direction of track {link} ({axis} component)"
    if label.startswith("CMM frame rotation about "):
        return f"how the CMM is turned to the robot's base (about {label[-1].upper()})"
    if label.startswith("CMM frame "):
        return f"where the CMM stands to the robot's base ({label[-1].upper()})"
    return {"beta tilt": "the tilt of plane beta on the platform",
            "gamma azimuth": "the direction of plane gamma on the platform (azimuth)",
            "gamma elevation": "the direction of plane gamma on the platform (elevation)"
            }.get(label, label)


def _part(label):
    """``(link or None, what moves, axis or None)`` of an unknown's label, for sentences."""
    if label.startswith("link "):
        head, name = label.rsplit(" ", 1)
        letter, axis = name.split("_")
        what = {"P": "platform joint", "B": "carriage joint at home",
                "u": "track direction"}[letter]
        return head.split()[1], what, _COORDINATE.get(axis, axis)
    if label.startswith("CMM frame rotation about "):
        return None, "the CMM's turn to the base about", label[-1].upper()
    if label.startswith("CMM frame "):
        return None, "the CMM's place to the base along", label[-1].upper()
    return None, unknown_words(label), None


def combination_words(components, determined=False):
    """A combination of unknowns (``{label: weight}``, the largest weight 1) as a motion in
    words: what moves along which axis, the signs relative to the first ("+Z and -Y": one
    up while the other down). ``determined``: the poses see it faintly (else not at all)."""
    items = sorted(components.items(), key=lambda kv: -abs(kv[1]))
    tail = ("these poses see it only faintly" if determined
            else "it moves no probe point of these poses")
    pair = _link_ends(items)
    if pair:
        link, axis, same = pair
        return (f"Link {link}: its platform joint and its carriage joint shifted "
                f"{'together' if same else 'against each other'} along {axis}: {tail}.")
    shown, more = items[:NAMED_COMPONENTS], len(items) - NAMED_COMPONENTS
    first = shown[0][1]
    parts = [(_part(label), "+" if weight * first > 0 else "-") for label, weight in shown]
    links = {link for (link, _, _), _ in parts}
    one_link = len(links) == 1 and None not in links
    groups = []   # [(link, what), [signed axes]] in order of size
    for (link, what, axis), sign in parts:
        key = (link, what)
        if groups and groups[-1][0] == key:
            groups[-1][1].append((sign, axis))
        else:
            groups.append((key, [(sign, axis)]))
    pieces = []
    for (link, what), axes in groups:
        owner = "its" if one_link else (f"link {link}'s" if link else "")
        if axes[0][1] is None:  # an angle of a plane: no axis, only more or less
            pieces.append(f"{what} {'growing' if axes[0][0] == '+' else 'shrinking'}")
            continue
        towards = " and ".join(f"{sign}{axis}" for sign, axis in axes)
        if link is None:
            pieces.append(f"{what} {towards}")
        elif what == "track direction":
            pieces.append(f"{owner} track direction turning towards {towards}")
        else:
            pieces.append(f"{owner} {what} moving along {towards}")
    text = (", ".join(pieces[:-1]) + " and " + pieces[-1] + " together" if len(pieces) > 1
            else pieces[0]).strip()
    text = f"Link {links.pop()}: {text}" if one_link else _capital(text)
    return (text + (f" (and {more} more parameter{'s' if more > 1 else ''})" if more > 0
                    else "") + f": {tail}.")


#: Unknowns named in one combination's sentence (the largest ones).
NAMED_COMPONENTS = 3
#: Why a link's two ends shifting together goes unseen, said once.
LINK_ENDS_NOTE = ("A link's two ends shifting alike change nothing a pose measures unless the "
                  "platform turns: poses that only translate see just the difference of the "
                  "ends.")


def _link_ends(items):
    """(link, axis, same way) when ``items`` are the P and B of one link along one axis."""
    if len(items) != 2 or not all(label.startswith("link ") for label, _ in items):
        return None
    heads = {label.rsplit(" ", 1)[0] for label, _ in items}
    names = sorted(label.rsplit(" ", 1)[1] for label, _ in items)
    if len(heads) != 1 or [n[0] for n in names] != ["B", "P"] or names[0][1:] != names[1][1:]:
        return None
    axis = _COORDINATE.get(names[0].split("_")[1], names[0])
    return heads.pop().split()[1], axis, items[0][1] * items[1][1] > 0


def _capital(text):
    return text[:1].upper() + text[1:]


def identifiability_paragraphs(data, advice=None, poses=0, missing_h_reason=None, std=None):
    """The identifiability report as paragraphs of plain text.

    ``data``: ``CalibrationResult.identifiability`` (full method: rank, unknowns, rows,
    condition, unresolved, weak; seed method: per_link); ``advice``: the
    ``engine.plan.pose_advice.PoseAdvice`` of the poses measured (None: not worked out,
    ``missing_h_reason`` says why); ``poses``: how many poses were used; ``std`` (60,)
    the parameters' standard deviations (mm, unit-free) for the least precise ones.
    """
    if not data:
        return ["This result holds no identifiability figures."]
    out = []
    seed = "per_link" in data
    out += _seed_paragraphs(data, poses) if seed else _full_paragraphs(data, poses)
    determined = (all(int(l["rank"]) >= int(l["free_parameters"]) for l in data["per_link"])
                  if seed else int(data["rank"]) >= int(data["unknowns"]))
    if determined:  # an undetermined fit's deviations say nothing along what it lacks
        out += precision_paragraphs(std)
    advice_text = advice_paragraphs(advice, missing_h_reason, fit_determined=determined)
    if seed and advice is not None:
        # The advice is the full method's (all probe points at once): say so.
        advice_text[-1] += (" (Worked out for the full method, which fits all the probe "
                            "points at once; poses that help it help every link's fit too.)")
    return out + advice_text


def _full_paragraphs(data, poses):
    rank, unknowns = int(data["rank"]), int(data["unknowns"])
    used = f"These {poses} poses" if poses else "The poses measured"
    out = []
    if rank >= unknowns:
        out.append(f"{used} determine every one of the {unknowns} unknowns the calibration "
                   f"solves for (the robot's joints and track directions, where the CMM "
                   f"stands, and the planes' angles on the platform).")
    else:
        missing = unknowns - rank
        needed = more_poses_needed(rank, unknowns)
        out.append(f"{used} leave {missing} of the {unknowns} unknowns undetermined: along "
                   f"the combinations below the measurements say nothing, so the identified "
                   f"values there are not measured and should not be used. At least "
                   f"{needed} more pose{'s' if needed > 1 else ''} "
                   f"{'are' if needed > 1 else 'is'} needed (each pose tells at most "
                   f"{EQUATIONS_PER_POSE} things: its position and its three angles), and "
                   f"they must move the platform differently from the poses measured.")
        items = data.get("unresolved") or []
        lines = [f"• {combination_words(item['components'])}"
                 for item in items[:NAMED_COMBINATIONS]]
        if len(items) > NAMED_COMBINATIONS:
            lines.append(f"• ... and {len(items) - NAMED_COMBINATIONS} more.")
        if any(_link_ends(sorted(i["components"].items(), key=lambda kv: -abs(kv[1])))
               for i in items):
            lines.append(LINK_ENDS_NOTE)
        if lines:
            out.append("What the data cannot determine (the signs say which way each part "
                       "moves with the first: +Z and -Y, one along Z while the other goes "
                       "back along Y):\n" + "\n".join(lines))
    condition = data.get("condition")
    if condition is not None and math.isfinite(float(condition)):
        out.append(f"The best determined combination of parameters is {float(condition):.3g} "
                   f"times better determined than the worst (the condition number: 1 would "
                   f"be ideal; the CMM's noise is amplified that much more along the worst).")
    weak = data.get("weak") or []
    if weak and rank >= unknowns:
        hardly = [w for w in weak if w.get("hardly_determined")]
        if hardly:
            out.append(f"{len(hardly)} combination{'s are' if len(hardly) > 1 else ' is'} "
                       f"hardly determined (more than {1 / WEAK_RTOL:.0f} times worse than the "
                       f"best): along {'them' if len(hardly) > 1 else 'it'} the identified "
                       f"values are little better than the nominal's guesses.\n" + "\n".join(
                           f"• {combination_words(w['components'], determined=True)}"
                           for w in hardly[:NAMED_COMBINATIONS]))
        else:
            out.append("Least well determined:\n" + "\n".join(
                f"• {combination_words(w['components'], determined=True)}" for w in weak[:1]))
    return out


def _seed_paragraphs(data, poses=0):
    lines = []
    short_links = []
    for link in data["per_link"]:
        short = int(link["free_parameters"]) - int(link["rank"])
        if short > 0:
            short_links.append((link["link"], short))
    at = f"each of these {poses} poses" if poses else "every pose"
    out = [f"The paper's method fits each link's 9 parameters on its own, from the link's "
           f"equation at {at} (eqn 9)."]
    if short_links:
        needed = max(s for _, s in short_links)
        for link, short in short_links:
            lines.append(f"• link {link}: {short} combination{'s' if short > 1 else ''} of its "
                         f"joints and track direction cannot be told apart")
        out.append("These poses do not determine every link:\n" + "\n".join(lines) +
                   f"\nAt least {needed} more pose{'s' if needed > 1 else ''} "
                   f"{'are' if needed > 1 else 'is'} needed (each pose adds one equation per "
                   f"link).")
    else:
        worst = max(data["per_link"], key=lambda l: float(l["condition"] or math.inf))
        out.append(f"Every link's parameters are determined; the worst determined is link "
                   f"{worst['link']} (condition number {float(worst['condition']):.3g}: the "
                   f"CMM's noise is amplified that much along its weakest combination).")
    return out


#: Parameters named as the least precisely identified.
LEAST_PRECISE = 3


def precision_paragraphs(std):
    """The parameters identified least precisely (largest standard deviation), in words:
    the lengths (mm) and the track directions (their components' std as an angle)."""
    if std is None:
        return []
    std = np.asarray(std, dtype=float).reshape(-1)
    if std.size != 60 or not np.any(np.isfinite(std)):
        return []
    names = [(link, name) for link in range(1, 7) for name in LINK_PARAMETER_NAMES]
    lengths = [(s, f"{name[0]}{link}{name[1:]} ({parameter_meaning(name, link)})")
               for (link, name), s in zip(names, std)
               if PARAMETER_UNITS[name] == "mm" and math.isfinite(s)]
    lengths.sort(key=lambda item: -item[0])
    text = ", ".join(f"{words} +-{s:.3g} mm" if s >= 0.1 else f"{words} +-{s * 1000:.3g} um"
                     for s, words in lengths[:LEAST_PRECISE])
    tracks = std.reshape(6, 10)[:, 6:9]
    worst = int(np.nanargmax(np.nanmax(tracks, axis=1))) if np.any(np.isfinite(tracks)) else None
    track = ("" if worst is None else
             f"; the least precise track direction is track {worst + 1}'s, "
             f"+-{math.degrees(float(np.nanmax(tracks[worst]))) * 60:.3g} arc-minutes")
    return [f"Least precisely identified (one standard deviation): {text}{track}. The "
            f"more poses, and the more they differ, the smaller these get."]


def advice_paragraphs(advice, missing_h_reason=None, fit_determined=False):
    """Which motions from home would help most, in words (``engine.plan.pose_advice``).

    ``fit_determined``: the calibration's own report found every unknown determined; when
    the advice's analysis at the nominal does not, the words say why both are true."""
    if advice is None:
        return [f"Which poses would help cannot be worked out: "
                f"{missing_h_reason or 'the motor displacements of the poses are not known'}."]
    helping, motions = [], set()
    for c in advice.candidates:  # best first: the better sign of each motion
        if _helps(c, advice) and (c.kind, c.axis) not in motions:
            motions.add((c.kind, c.axis))
            helping.append(c)
    helping = helping[:HELPING_POSES]
    if not advice.candidates:
        return ["None of the simple motions tried (a translation along or a tilt about X, Y "
                "or Z from home) is within the robot's strokes and away from its singular "
                "poses: Drive the robot: Plan poses finds poses that are."]
    if not helping:
        return ["None of the simple motions tried (a translation along or a tilt about X, Y "
                "or Z from home) would determine the parameters noticeably better."]
    lines = []
    preface = ""
    if fit_determined and advice.rank_before < advice.unknowns:
        preface = (f"At the nominal geometry these poses leave "
                   f"{advice.unknowns - advice.rank_before} combinations undetermined: the fit "
                   f"tells them apart only through the robot's small deviations from its "
                   f"design, so they are hardly determined.\n")
    for c in helping:
        if advice.rank_before < advice.unknowns:
            gained = c.rank_after - advice.rank_before
            what = (f"determines {gained} more of the undetermined combinations"
                    + (", then every unknown is determined" if c.rank_after == advice.unknowns
                       else ""))
        else:
            what = (f"makes the worst determined combination "
                    f"{c.smallest_after / advice.smallest_before:.2f} times better determined")
        lines.append(f"• a {c.words} from home: {what}")
    kinds = {c.kind for c in helping}
    tied = [c for c in advice.candidates if c.rank_after == advice.best.rank_after]
    too_few = advice.rank_before < advice.unknowns and \
        {c.kind for c in tied} == {"translation", "rotation"}
    axes = ", ".join(sorted({c.axis for c in helping}))
    hint = ("Almost any further pose helps as much: these poses are too few" if too_few else
            f"Turning the platform (about {axes}) is what these poses lack"
            if kinds == {"rotation"} else
            f"Moving the platform along {axes} is what these poses lack"
            if kinds == {"translation"} else "Motions like these are what these poses lack")
    return [preface + "Poses that would help most (each tried alone, added to the poses "
            "measured, with the robot's strokes respected):\n" + "\n".join(lines) +
            f"\n{hint}. Add several {'' if too_few else 'such '}poses at different positions "
            f"{'and angles ' if too_few else ''}(Drive the robot: Plan "
            f"poses chooses a full set for you)."]


def _helps(candidate, advice):
    """A candidate helps when it does at least half as much as the best one (and something)."""
    best = advice.best
    if advice.rank_before < advice.unknowns:
        return candidate.rank_after > advice.rank_before and \
            candidate.rank_after >= best.rank_after
    gain = candidate.smallest_after - advice.smallest_before
    return gain > 0.01 * advice.smallest_before and \
        gain >= 0.5 * (best.smallest_after - advice.smallest_before)


__all__ = ["ResultsContent", "Figure", "results_content", "table_one_view_cells",
           "table_two_view_cells", "identifiability_paragraphs", "combination_words",
           "unknown_words", "advice_paragraphs", "TABLE_ONE_HEADER", "FIGURE_DPI"]
