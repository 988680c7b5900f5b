"""What is said of a robot being defined (usecases/robot_definition_summary.py): each
link's state, the status line and a link's values in {p}."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.robot.kinematics import jacobian_condition
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.robot.robot_definition import (LinkGeometry, LinkProblem,
                                                                RobotDefinition, define_robot)
from ThreePlanesWorkbench.usecases.robot_definition_summary import (definition_status,
                                                                    link_state,
                                                                    link_values_text)


@pytest.fixture(scope="module")
def links():
    """The default robot drawn with {p} at home as the document's frame: joints, track ends."""
    nominal = default_nominal()
    ends = nominal.B[:, None, :] + nominal.stroke[:, :, None] * nominal.u[:, None, :]
    return [LinkGeometry(nominal.P[i], nominal.B[i], ends[i]) for i in range(6)]


def test_a_defined_robot_gives_each_length_and_its_condition_number(links):
    definition = define_robot(links, np.eye(4))
    assert [link_state(definition, i, True) for i in range(1, 7)] == \
        [("ok", "ok: l = 95.000 mm")] * 6
    condition = jacobian_condition(default_nominal())
    assert definition_status(definition, links) == (
        "ok", f"The six links define the robot: condition number at home {condition:.3g}. "
              f"OK keeps it.")


def test_a_link_off_its_track_is_named_in_its_line_and_in_the_status(links):
    moved = list(links)
    moved[2] = LinkGeometry(links[2].platform, links[2].carriage + [0.5, 0, 0], links[2].track)
    definition = define_robot(moved, np.eye(4))
    state, text = link_state(definition, 3, True)
    assert state == "error" and "0.5 mm off its track's line" in text
    assert link_state(definition, 1, True) == ("ok", "features picked")  # no nominal yet
    assert definition_status(definition, moved) == (
        "warning", "6 of 6 links picked. Link 3 fails a check.")


def test_a_link_not_picked_is_incomplete_not_an_error(links):
    partial = list(links)
    partial[3] = None
    missing = LinkProblem(4, "geometry", "no platform joint picked")
    definition = RobotDefinition(problems=[missing])
    assert link_state(definition, 4, False) == ("incomplete", "not defined")
    assert link_state(definition, 4, True) == ("incomplete", "no platform joint picked")
    assert definition_status(definition, partial) == ("incomplete", "5 of 6 links picked.")
    general = RobotDefinition(problems=[LinkProblem(0, "distinct", "two links share B")])
    assert definition_status(general, links) == ("error", "Not usable: two links share B")


def test_a_links_values_are_given_in_the_platform_frame(links):
    # The platform frame 100 mm along x of the document: every point 100 mm less in {p}.
    dTp = np.eye(4)
    dTp[0, 3] = 100.0
    shifted = LinkGeometry(links[1].platform + [100, 0, 0], links[1].carriage + [100, 0, 0],
                           links[1].track + [100, 0, 0])
    nominal = default_nominal()
    P, B = nominal.P[1], nominal.B[1]
    assert link_values_text(dTp, shifted).splitlines() == [
        "in {p}, mm",
        "P " + "".join(f"{v:7.2f}" for v in P),
        "B " + "".join(f"{v:7.2f}" for v in B),
        "u " + "".join(f"{v + 0.0:7.3f}" for v in nominal.u[1]),
        "stroke -40.000..40.000", "l     95.0000", "|P-B| 95.0000", "B off track 0.0000"]
