"""The identifiability report in plain words: what the poses cannot determine, how well the
rest is determined, the parameters identified least precisely, and the poses that would help.

Each function takes a calibration's figures (``CalibrationResult.identifiability``, the
standard deviations, ``engine.plan.pose_advice.PoseAdvice``) and returns paragraphs of
plain text, without the method's jargon (no rank, Jacobian or singular value): what the
results view shows on its Identifiability tab (``usecases.results_content``);
:func:`more_poses_text` says in one sentence what the Calibrate panel shows: how many
more poses at least.
"""

import math

import numpy as np

from ThreePlanesWorkbench.engine.identify.identifiability import (EQUATIONS_PER_POSE, WEAK_RTOL,
                                                                  more_poses_needed)
from ThreePlanesWorkbench.report.tables import (LINK_PARAMETER_NAMES, PARAMETER_UNITS,
                                                parameter_meaning)

#: Undetermined combinations named one by one before "and N more".
NAMED_COMBINATIONS = 8
#: Candidate motions listed as helping (the best ones).
HELPING_POSES = 3

_COORDINATE = {"x": "X", "y": "Y", "z": "Z"}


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


def more_poses_text(data):
    """What the poses lack, in words ("" when they determine every unknown): how many more
    poses at least (``engine.identify.identifiability.more_poses_needed``)."""
    if not data:
        return ""
    if "per_link" in data:  # the paper's method: each pose adds one equation per link
        needed = max((link["free_parameters"] - link["rank"] for link in data["per_link"]),
                     default=0)
        adds = "one equation per link"
    elif data.get("rank") is not None and data.get("unknowns") is not None:
        needed = more_poses_needed(data["rank"], data["unknowns"])
        adds = f"at most {EQUATIONS_PER_POSE} equations"
    else:
        return ""
    if needed <= 0:
        return ""
    poses = "1 more pose is" if needed == 1 else f"{needed} more poses are"
    return (f"At least {poses} needed (each pose adds {adds}), moving the links differently "
            f"from the poses measured (Drive the robot: Plan poses).")


__all__ = ["identifiability_paragraphs", "combination_words", "unknown_words",
           "precision_paragraphs", "advice_paragraphs", "more_poses_text"]
