"""Labels placed on the screen so that they do not overlap (numpy only, no Coin).

The frames of a calibration plan stand a few millimetres apart: their labels, written
at each frame's origin, covered one another and the axes. Each label is placed in
screen pixels near its anchor (the projected origin), at the first spot of a spiral
around it that overlaps no label placed before it, no other anchor and no drawn line
(the axes), and stays inside the viewport; the spiral starts on the side away from
the labels' centre, so that labels fan out of a cluster. Where no spot is free of
lines, the first free of labels and anchors is taken. A label moved off its anchor
gets a leader line back to it.

Pixels: x to the right, y up (Coin's normalized screen coordinates times the viewport
size); a label's box is ``(x0, y0, x1, y1)`` with its text's baseline at ``y0``.
"""

import numpy as np

#: Directions tried around an anchor, and the rings of growing distance (px).
DIRECTIONS = 16
RINGS = 32
RING_STEP_PX = 8.0
#: Spacing (px) of the points a line is sampled at to keep labels off it: less than a
#: label's height, so that no line crosses a label between two samples.
LINE_SAMPLE_PX = 4.0
#: Room kept free between two labels and around an anchor (px).
GAP_PX = 2.0
ANCHOR_PX = 3.0
#: Directions in the order tried: "away" first, then turning alternately either side
#: (0, 1, -1, 2, -2, ...) in steps of 1/DIRECTIONS of a turn.
TURNS = np.array([(k + 1) // 2 * (1 if k % 2 else -1) for k in range(DIRECTIONS)], float)


def _overlaps(boxes, others, gap):
    """(C,) bool: which of ``boxes`` (C, 4) overlap any of ``others`` (K, 4) by more than
    ``-gap`` (so boxes closer than ``gap`` count as overlapping)."""
    if len(others) == 0:
        return np.zeros(len(boxes), bool)
    b = boxes[:, None, :]
    o = others[None, :, :]
    apart = ((b[..., 2] + gap <= o[..., 0]) | (o[..., 2] + gap <= b[..., 0])
             | (b[..., 3] + gap <= o[..., 1]) | (o[..., 3] + gap <= b[..., 1]))
    return ~np.all(apart, axis=1)


def line_samples(segments, spacing=LINE_SAMPLE_PX):
    """Points (P, 2) px along ``segments`` (M, 2, 2 px: start, end) at most ``spacing``
    apart, ends included."""
    segments = np.asarray(segments, float).reshape(-1, 2, 2)
    segments = segments[np.all(np.isfinite(segments), axis=(1, 2))]  # (behind the camera)
    if len(segments) == 0:
        return np.zeros((0, 2))
    lengths = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    steps = int(np.clip(np.ceil(lengths.max() / spacing), 1, 400))
    t = np.linspace(0.0, 1.0, steps + 1)[None, :, None]
    return (segments[:, None, 0] + t * (segments[:, None, 1] - segments[:, None, 0])
            ).reshape(-1, 2)


class LineRaster:
    """Which cells of the viewport the lines cross, as a summed-area table: whether a box
    holds a line is four look-ups, whatever the number of lines (a crowd's axes are
    thousands of sample points, and a label tries hundreds of spots)."""

    def __init__(self, points, viewport, cell=LINE_SAMPLE_PX / 2):
        self.cell = float(cell)
        nx, ny = (int(np.ceil(v / self.cell)) + 1 for v in viewport)
        grid = np.zeros((ny, nx), np.int32)
        points = np.asarray(points, float).reshape(-1, 2)
        cells = np.floor(points / self.cell).astype(int) if len(points) else np.zeros((0, 2), int)
        keep = ((cells[:, 0] >= 0) & (cells[:, 0] < nx) & (cells[:, 1] >= 0)
                & (cells[:, 1] < ny))
        grid[cells[keep, 1], cells[keep, 0]] = 1
        self.table = np.zeros((ny + 1, nx + 1), np.int32)
        self.table[1:, 1:] = grid.cumsum(axis=0).cumsum(axis=1)

    def covers(self, boxes, margin=1.0):
        """(C,) bool: which of ``boxes`` (C, 4 px) hold a line, ``margin`` px around
        them included."""
        boxes = np.asarray(boxes, float).reshape(-1, 4)
        ny, nx = self.table.shape[0] - 1, self.table.shape[1] - 1
        x0 = np.clip(np.floor((boxes[:, 0] - margin) / self.cell).astype(int), 0, nx)
        y0 = np.clip(np.floor((boxes[:, 1] - margin) / self.cell).astype(int), 0, ny)
        x1 = np.clip(np.floor((boxes[:, 2] + margin) / self.cell).astype(int) + 1, 0, nx)
        y1 = np.clip(np.floor((boxes[:, 3] + margin) / self.cell).astype(int) + 1, 0, ny)
        t = self.table
        return (t[y1, x1] - t[y0, x1] - t[y1, x0] + t[y0, x0]) > 0


def place_labels(anchors, sizes, viewport, avoid=(), segments=()):
    """Lower-left corners (N, 2) px of labels of ``sizes`` (N, 2: width, height px) near
    ``anchors`` (N, 2 px), none overlapping another or the boxes ``avoid`` (K, 4 px:
    labels already on the screen), none on an anchor, inside ``viewport`` (width, height
    px) where there is room, and off the lines ``segments`` (M, 2, 2 px) where there is
    room.

    A label that finds no free spot within ``RINGS`` rings goes up and right of its
    anchor (overlapping, but still there)."""
    anchors = np.asarray(anchors, float).reshape(-1, 2)
    sizes = np.asarray(sizes, float).reshape(-1, 2)
    n = len(anchors)
    corners = np.zeros((n, 2))
    if n == 0:
        return corners
    width, height = (float(v) for v in viewport)
    centre = anchors.mean(axis=0)
    anchor_boxes = np.hstack([anchors - ANCHOR_PX, anchors + ANCHOR_PX])
    placed = np.array(avoid, float).reshape(-1, 4)
    raster = LineRaster(line_samples(segments, LINE_SAMPLE_PX / 2), viewport)
    for i in range(n):
        w, h = sizes[i]
        away = anchors[i] - centre
        start = np.arctan2(away[1], away[0]) if np.hypot(*away) > 1.0 else np.pi / 4
        theta = start + TURNS * (2.0 * np.pi / DIRECTIONS)
        # Box centres on rings: the first ring just clears the anchor.
        clear = 0.5 * np.hypot(w, h) + ANCHOR_PX + GAP_PX
        radii = clear + RING_STEP_PX * np.arange(RINGS)
        r = np.repeat(radii, DIRECTIONS)
        t = np.tile(theta, RINGS)
        middles = anchors[i] + np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
        boxes = np.hstack([middles - [w / 2, h / 2], middles + [w / 2, h / 2]])
        inside = ((boxes[:, 0] >= 0) & (boxes[:, 1] >= 0)
                  & (boxes[:, 2] <= width) & (boxes[:, 3] <= height))
        free = (inside & ~_overlaps(boxes, placed, GAP_PX)
                & ~_overlaps(boxes, np.delete(anchor_boxes, i, axis=0), 0.0))
        clear_of_lines = free & ~raster.covers(boxes)
        if clear_of_lines.any():
            box = boxes[np.argmax(clear_of_lines)]
        elif free.any():
            box = boxes[np.argmax(free)]
        else:
            box = np.array([anchors[i, 0] + ANCHOR_PX, anchors[i, 1] + ANCHOR_PX,
                            anchors[i, 0] + ANCHOR_PX + w, anchors[i, 1] + ANCHOR_PX + h])
        corners[i] = box[:2]
        placed = np.vstack([placed, box])
    return corners


def leader_end(anchor, corner, size):
    """The point of the label's box (lower-left ``corner``, ``size``) nearest ``anchor``:
    where its leader line ends (px)."""
    anchor = np.asarray(anchor, float)
    low = np.asarray(corner, float)
    return np.clip(anchor, low, low + np.asarray(size, float))
