"""Nominal parameters from CAD geometry (engine.robot.robot_definition): frames and the link checks."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, pose_to_matrix
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.robot.robot_definition import (JACOBIAN_CONDITION_ERROR,
                                                                LinkGeometry,
                                                                define_robot, to_platform_frame)

#: The robot drawn somewhere in the document: {p} at home seen from {d}.
dTp = pose_to_matrix(np.array([250.0, -40.0, 615.0, 33.0, -12.0, 71.0]))


def to_document(points):
    points = np.asarray(points, dtype=float)
    return points @ dTp[:3, :3].T + dTp[:3, 3]


def drawn_links(params, stated_lengths=False):
    """The geometry a CAD model of ``params`` has, in {d}: joints, track ends, lengths."""
    ends = params.B[:, None, :] + params.stroke[:, :, None] * params.u[:, None, :]
    return [LinkGeometry(to_document(params.P[i]), to_document(params.B[i]),
                         to_document(ends[i]), params.l[i] if stated_lengths else None)
            for i in range(6)]


def test_round_trip_of_the_default_robot_through_a_rigid_placement():
    nominal = default_nominal()
    for stated in (False, True):
        out = define_robot(drawn_links(nominal, stated), dTp)
        assert out.problems == []
        # A rigid transform there and back of ~600 mm coordinates: 1e-11 mm is rounding.
        assert np.allclose(out.params.P, nominal.P, atol=1e-11)
        assert np.allclose(out.params.B, nominal.B, atol=1e-11)
        assert np.allclose(out.params.u, nominal.u, atol=1e-13)
        assert np.allclose(out.params.l, nominal.l, atol=1e-11)
        assert np.allclose(out.params.stroke, nominal.stroke, atol=1e-11)
        assert out.condition == pytest.approx(kinematics.jacobian_condition(nominal), rel=1e-9)
        assert np.all(out.track_offset < 1e-11) and np.all(np.abs(out.closure) < 1e-11)


def test_a_joint_moved_in_the_document_moves_by_the_same_vector_in_the_platform_frame():
    links = drawn_links(default_nominal())
    before = define_robot(links, dTp).params
    step = np.array([0.3, -0.8, 0.52])  # 1 mm in {d}
    links[2].platform = links[2].platform + step
    after = define_robot(links, dTp).params
    moved = after.P - before.P
    assert np.allclose(moved[2], invert_transform(dTp)[:3, :3] @ step, atol=1e-12)
    assert np.allclose(np.delete(moved, 2, axis=0), 0.0, atol=1e-12)
    # The length is the joints' distance at home: it follows the joint.
    assert after.l[2] == pytest.approx(np.linalg.norm(after.P[2] - after.B[2]), abs=1e-12)


def test_u_points_toward_the_platform_joint_whichever_way_the_track_is_drawn():
    nominal = default_nominal()
    links = drawn_links(nominal)
    links[4].track = links[4].track[::-1].copy()
    params = define_robot(links, dTp).params
    assert np.allclose(params.u, nominal.u, atol=1e-13)
    assert np.allclose(params.stroke, nominal.stroke, atol=1e-11)
    links[4].reversed = True
    params = define_robot(links, dTp).params
    assert np.allclose(params.u[4], -nominal.u[4], atol=1e-13)
    assert np.allclose(params.stroke[4], -nominal.stroke[4][::-1], atol=1e-11)


def test_picked_limits_bound_the_stroke_projected_on_the_track():
    nominal = default_nominal()
    links = drawn_links(nominal)
    # Two end stops beside the track (3 mm off its line), at -12 and +30 mm from home.
    side = np.cross(nominal.u[1], [1.0, 0.0, 0.0])
    side = 3.0 * side / np.linalg.norm(side)
    stops = nominal.B[1] + side + np.outer([30.0, -12.0], nominal.u[1])
    links[1].limits = to_document(stops)
    params = define_robot(links, dTp).params
    assert np.allclose(params.stroke[1], [-12.0, 30.0], atol=1e-11)
    assert np.allclose(np.delete(params.stroke, 1, axis=0), np.delete(nominal.stroke, 1, axis=0))


def test_a_carriage_joint_off_its_track_is_named_with_its_distance():
    links = drawn_links(default_nominal())
    sideways = np.cross(links[3].track[1] - links[3].track[0], [1.0, 0.0, 0.0])
    links[3].carriage = links[3].carriage + 0.01 * sideways / np.linalg.norm(sideways)
    out = define_robot(links, dTp)
    assert out.params is None
    assert [(p.link, p.check) for p in out.errors] == [(4, "on track")]
    assert "0.01 mm off its track's line" in out.errors[0].message
    assert out.track_offset[3] == pytest.approx(0.01, abs=1e-12)
    # A wider tolerance (a rail whose joint rides beside it) accepts it.
    assert define_robot(links, dTp, on_track_tolerance=0.02).params is not None


def test_home_beyond_the_end_of_the_track():
    nominal = default_nominal()
    links = drawn_links(nominal)
    links[0].track = to_document(nominal.B[0] + np.outer([5.0, 45.0], nominal.u[0]))
    out = define_robot(links, dTp)
    assert [(p.link, p.check) for p in out.errors] == [(1, "on track")]
    assert "5 mm beyond the start of its track" in out.errors[0].message


def test_a_stated_length_that_does_not_close_home():
    nominal = default_nominal()
    links = drawn_links(nominal, stated_lengths=True)
    links[5].length = nominal.l[5] + 0.25
    out = define_robot(links, dTp)
    assert [(p.link, p.check) for p in out.errors] == [(6, "closure")]
    assert out.closure[5] == pytest.approx(-0.25, abs=1e-11)
    assert "-0.25 mm" in out.errors[0].message


def test_the_same_link_picked_twice():
    links = drawn_links(default_nominal())
    links[4] = LinkGeometry(links[1].platform, links[1].carriage, links[1].track)
    out = define_robot(links, dTp)
    assert [(p.link, p.check, p.message) for p in out.errors] == [
        (5, "distinct", "is the same link as link 2")]


def test_coincident_platform_joints_make_the_robot_singular_at_home():
    """Six links to one platform point leave the rotations about it free: rank 3."""
    nominal = default_nominal()
    P = np.tile([0.0, 0.0, -20.0], (6, 1))
    B = nominal.B.copy()
    links = [LinkGeometry(to_document(P[i]), to_document(B[i]),
                          to_document(B[i] + np.outer(nominal.stroke[i], nominal.u[i])))
             for i in range(6)]
    out = define_robot(links, dTp)
    assert out.params is None
    assert out.condition > JACOBIAN_CONDITION_ERROR
    assert {p.check for p in out.problems} == {"conditioning"}
    assert sorted(p.link for p in out.problems) == [1, 2, 3, 4, 5, 6]


def test_a_badly_conditioned_robot_is_warned_of_and_names_the_dependent_links():
    """Tracks 1 and 2 tilted toward each other until their links nearly coincide in
    direction: the nominal is usable, the message names links 1 and 2."""
    nominal = default_nominal()
    P, B = nominal.P.copy(), nominal.B.copy()
    P[1] = P[0] + [0.0, 0.0, 0.05]   # link 2's platform joint 0.05 mm above link 1's
    B[1] = B[0] + [0.0, 0.0, 0.05]
    B[1, :2] += 0.5 * (nominal.B[1, :2] - nominal.B[0, :2]) / np.linalg.norm(
        nominal.B[1, :2] - nominal.B[0, :2])
    links = [LinkGeometry(to_document(P[i]), to_document(B[i]),
                          to_document(B[i] + np.outer(nominal.stroke[i], nominal.u[i])))
             for i in range(6)]
    out = define_robot(links, dTp)
    warned = sorted(p.link for p in out.warnings if p.check == "conditioning")
    assert out.errors == [] and out.params is not None
    assert warned[:2] == [1, 2], out.problems
    assert out.condition > 100


def test_to_platform_frame_inverts_the_placement():
    points = np.random.default_rng(1).normal(0, 100, (5, 3))
    assert np.allclose(to_platform_frame(dTp, to_document(points)), points, atol=1e-11)


def test_links_not_defined_yet_leave_the_others_checked_alone():
    links = drawn_links(default_nominal(), stated_lengths=True)
    links[0].length += 0.01
    links[2] = links[5] = None
    out = define_robot(links, dTp)
    assert out.params is None and np.isnan(out.condition)
    assert [(p.link, p.check) for p in out.problems] == [(1, "closure")]
    assert np.isnan(out.closure[2]) and out.closure[0] == pytest.approx(-0.01, abs=1e-11)
