"""What is said of a robot being defined on the CAD model: each link's state and message
from the definition's checks, the definition's status line, and a link's values in the
platform frame {p} (mm) as rows of text.

The Define the robot panel shows these (``gui/panel_robot_definition.py``); the checks
themselves are ``engine.robot.robot_definition``'s. States are "ok", "warning",
"error" and "incomplete" (nothing wrong yet, something not picked).
"""

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.robot.robot_definition import to_platform_frame, track_axis


def link_state(definition, link, picked):
    """``(state, text)`` of link ``link`` (1..6) for its line in the Links list.

    ``definition``: the ``RobotDefinition`` of the picks; ``picked``: whether any of the
    link's required features (platform joint, carriage joint, track) is picked.
    """
    problems = definition.problems_of(link)
    errors = [p for p in problems if p.severity == "error"]
    if errors:
        missing_only = all(p.check == "geometry" and p.message.startswith("no ")
                           for p in errors)
        if missing_only:
            return ("incomplete", "not defined" if not picked else errors[0].message)
        return "error", "; ".join(p.message for p in errors)
    if problems:
        return "warning", "; ".join(p.message for p in problems)
    params = definition.params
    if params is None:
        return "ok", "features picked"
    return "ok", f"ok: l = {params.l[link - 1]:.3f} mm"


def definition_status(definition, geometry):
    """``(state, text)`` of the whole definition: a problem of no one link, the robot
    defined (with its condition number at home), or how many links are picked and
    which fail a check. ``geometry``: per link (0-based) its geometry, None when not read.
    """
    general = [p for p in definition.problems if p.link == 0]
    if general:
        return "error", f"Not usable: {general[0].message}"
    if definition.params is not None:
        warned = bool(definition.warnings)
        return ("warning" if warned else "ok",
                f"The six links define the robot: condition number at home "
                f"{definition.condition:.3g}{' (see the warnings)' if warned else ''}. "
                f"OK keeps it.")
    defined = sum(g is not None for g in geometry)
    failed = sorted({p.link for p in definition.errors if p.check != "geometry"
                     or geometry[p.link - 1] is not None})
    text = f"{defined} of {LINKS} links picked."
    if failed:
        verb = "fails" if len(failed) == 1 else "fail"
        text += f" Link {', '.join(map(str, failed))} {verb} a check."
    return ("warning" if failed else "incomplete"), text


def link_values_text(dTp, link_geometry):
    """A link's values in {p}: joints P and B, track direction u, stroke, length, |P-B| and
    how far B is off its track, one row each (mm); ``dTp`` (4, 4) the platform frame in
    the document's frame, ``link_geometry`` the link's features in the document's frame."""
    P, B = to_platform_frame(dTp, [link_geometry.platform, link_geometry.carriage])
    limits = (None if link_geometry.limits is None
              else to_platform_frame(dTp, link_geometry.limits))
    u, (lo, hi), offset = track_axis(P, B, to_platform_frame(dTp, link_geometry.track), limits,
                                     link_geometry.reversed)
    distance = float(((P - B) ** 2).sum() ** 0.5)
    length = distance if link_geometry.length is None else link_geometry.length

    def row(name, v, digits=2):
        # seven characters a number (round + 0.0: no "-0.000" for a zero component)
        return f"{name:<2}" + "".join(f"{round(c, digits) + 0.0:7.{digits}f}" for c in v)
    # Columns a 264 px panel shows whole (a wrapped row of numbers is unreadable).
    return "\n".join([
        "in {p}, mm", row("P", P), row("B", B), row("u", u, 3),
        f"stroke {lo:.3f}..{hi:.3f}", f"l     {length:.4f}", f"|P-B| {distance:.4f}",
        f"B off track {offset:.4f}"])
