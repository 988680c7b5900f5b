"""The screen layout of overlay labels (gui/label_layout.py: numpy only, no Coin): labels
of a crowd of anchors overlap neither each other nor another anchor, stay in the
viewport, keep off lines where there is room and stay near their anchors."""
import itertools

import numpy as np
import pytest

from ThreePlanesWorkbench.gui.label_layout import leader_end, line_samples, place_labels


def boxes_of(corners, sizes):
    return np.hstack([corners, corners + sizes])


def overlapping(a, b):
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def assert_apart(boxes, anchors, viewport):
    for a, b in itertools.combinations(boxes, 2):
        assert not overlapping(a, b), (a, b)
    for i, box in enumerate(boxes):
        assert 0 <= box[0] and box[2] <= viewport[0] and 0 <= box[1] and box[3] <= viewport[1]
        for j, anchor in enumerate(anchors):
            if i != j:
                assert not (box[0] < anchor[0] < box[2] and box[1] < anchor[1] < box[3])


@pytest.mark.parametrize("seed", range(5))
def test_a_crowd_of_21_labels_is_spread_apart_near_its_anchors(seed):
    # 21 pose numbers within 15 px of each other: written at their anchors they pile up
    rng = np.random.default_rng(seed)
    anchors = rng.normal([450, 350], 15, (21, 2))
    sizes = np.array([[8.0 * len(str(k)) + 1, 12.0] for k in range(21)])
    naive = boxes_of(anchors, sizes)
    assert sum(overlapping(a, b) for a, b in itertools.combinations(naive, 2)) > 20
    boxes = boxes_of(place_labels(anchors, sizes, (900, 700)), sizes)
    assert_apart(boxes, anchors, (900, 700))
    centres = 0.5 * (boxes[:, :2] + boxes[:, 2:])
    # 21 boxes of about 17 x 12 px fit on rings within 100 px of a 15 px crowd
    assert np.max(np.linalg.norm(centres - anchors, axis=1)) < 100


def test_labels_keep_off_lines_and_given_boxes():
    anchors = np.array([[100.0, 100.0], [110.0, 104.0]])
    sizes = np.array([[17.0, 12.0], [17.0, 12.0]])
    # a fan of lines from the first anchor over the up-right quarter, and a label there
    angles = np.linspace(0.0, np.pi / 2, 12)
    lines = np.stack([np.tile(anchors[0], (12, 1)),
                      anchors[0] + 80.0 * np.stack([np.cos(angles), np.sin(angles)], 1)], 1)
    taken = np.array([[60.0, 60.0, 95.0, 95.0]])
    boxes = boxes_of(place_labels(anchors, sizes, (300, 300), taken, lines), sizes)
    assert_apart(np.vstack([boxes, taken]), np.vstack([anchors, [[-10, -10]]]), (300, 300))
    samples = line_samples(lines, 1.0)
    for box in boxes:
        assert not np.any((samples[:, 0] > box[0]) & (samples[:, 0] < box[2])
                          & (samples[:, 1] > box[1]) & (samples[:, 1] < box[3]))


def test_a_viewport_too_small_still_places_every_label():
    anchors = np.full((5, 2), 10.0)
    sizes = np.full((5, 2), 12.0)
    corners = place_labels(anchors, sizes, (20, 20))
    assert corners.shape == (5, 2) and np.all(np.isfinite(corners))
    assert place_labels(np.zeros((0, 2)), np.zeros((0, 2)), (20, 20)).shape == (0, 2)


def test_line_samples_and_leader_ends():
    points = line_samples([[[0.0, 0.0], [10.0, 0.0]]], 4.0)
    np.testing.assert_allclose(points[[0, -1]], [[0, 0], [10, 0]])
    assert np.max(np.diff(points[:, 0])) <= 4.0
    # a leader ends on the nearest point of the label's box
    np.testing.assert_allclose(leader_end([0.0, 0.0], [5.0, -3.0], [10.0, 12.0]), [5.0, 0.0])
    np.testing.assert_allclose(leader_end([20.0, 20.0], [5.0, -3.0], [10.0, 12.0]), [15.0, 9.0])
