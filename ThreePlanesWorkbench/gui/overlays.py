"""Coin overlays: frame triads and probe point markers drawn over the model.

A triad is three lines from the frame's origin along its axes, X red, Y green,
Z blue, inside an ``SoAnnotation`` so it stays visible through solids. Frames
are (4, 4) homogeneous transforms in the document's frame (mm); Coin
multiplies row vectors, so the matrix goes in transposed.

Measured frames differ from nominal ones by micrometres; to make that visible
a frame is drawn at ``nominal . exp(factor . log(nominal^-1 . measured))``: the
deviation's translation and rotation vector scaled by the exaggeration factor.
"""

import numpy as np
from pivy import coin
from scipy.spatial.transform import Rotation

AXIS_COLOURS = ((0.9, 0.1, 0.1), (0.1, 0.7, 0.1), (0.15, 0.25, 0.95))  # X red, Y green, Z blue
MARKERS = {5: "CIRCLE_FILLED_5_5", 7: "CIRCLE_FILLED_7_7", 9: "CIRCLE_FILLED_9_9"}
#: Frames beyond which a TriadSet writes no labels: a 21-pose plan keeps its pose numbers,
#: a few hundred overlap into a blot.
MAX_LABELS = 30


def exaggerated(nominal, measured, factor):
    """The frame drawn for ``measured`` next to ``nominal`` with its deviation x ``factor``.

    Parameters
    ----------
    nominal, measured : (4, 4) array
        Frames in the same reference frame (mm).
    factor : float
        1 draws the measured frame itself.
    """
    nominal = np.asarray(nominal, float)
    delta = np.linalg.solve(nominal, np.asarray(measured, float))
    scaled = np.eye(4)
    scaled[:3, :3] = Rotation.from_rotvec(
        factor * Rotation.from_matrix(delta[:3, :3]).as_rotvec()).as_matrix()
    scaled[:3, 3] = factor * delta[:3, 3]
    return nominal @ scaled


def _sb_matrix(transform):
    m = np.asarray(transform, float)
    return coin.SbMatrix(*[float(v) for v in m.T.ravel()])


class Triad:
    """One frame triad: ``node`` is an ``SoAnnotation`` to put in a scene graph."""

    def __init__(self, transform=np.eye(4), size=20.0, label="", line_width=3.0, dashed=False):
        self.node = coin.SoAnnotation()
        self.node.setName("ThreePlanesTriad")
        self._matrix = coin.SoMatrixTransform()
        self._scale = coin.SoScale()
        style = coin.SoDrawStyle()
        style.lineWidth = line_width
        if dashed:
            style.linePattern = 0xF0F0
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        self.node.addChild(light)
        self.node.addChild(self._matrix)
        self.node.addChild(style)
        self._text = coin.SoText2()
        text_group = coin.SoSeparator()
        text_colour = coin.SoBaseColor()
        text_colour.rgb = (0.1, 0.1, 0.1)
        text_group.addChild(text_colour)
        text_group.addChild(self._text)
        self.node.addChild(text_group)
        self.node.addChild(self._scale)
        for axis, colour in enumerate(AXIS_COLOURS):
            group = coin.SoSeparator()
            base = coin.SoBaseColor()
            base.rgb = colour
            end = [0.0, 0.0, 0.0]
            end[axis] = 1.0
            coords = coin.SoCoordinate3()
            coords.point.setValues(0, 2, [[0.0, 0.0, 0.0], end])
            lines = coin.SoLineSet()
            lines.numVertices.setValue(2)
            group.addChild(base)
            group.addChild(coords)
            group.addChild(lines)
            self.node.addChild(group)
        self.set_transform(transform)
        self.set_size(size)
        self.set_label(label)

    def set_transform(self, transform):
        self.transform = np.array(transform, float)
        self._matrix.matrix.setValue(_sb_matrix(self.transform))

    def set_size(self, size):
        self.size = float(size)
        self._scale.scaleFactor.setValue(self.size, self.size, self.size)

    def set_label(self, label):
        self._text.string.setValue(label or "")

    def axis_end_points(self):
        """Ends of the X, Y, Z lines in the scene's frame (mm), shape (3, 3)."""
        return self.transform[:3, 3] + self.size * self.transform[:3, :3].T


class TriadSet:
    """Many frame triads in a fixed number of Coin nodes: ``node`` is an ``SoAnnotation``.

    One ``SoCoordinate3`` holds every frame's origin and axis ends, and one
    ``SoIndexedLineSet`` per axis colour draws that axis of all frames: eleven
    nodes whatever the number of frames (a :class:`Triad` per frame costs
    twenty, and a thousand of them make the view slow). Labels
    (``SoText2`` at each origin, two nodes per label) are drawn only for at
    most ``max_labels`` frames: beyond that they overlap into an unreadable
    blot anyway.

    ``transforms`` (N, 4, 4) frames in the scene's frame (mm); ``size`` axis
    length (mm); ``labels`` N strings or None.
    """

    def __init__(self, transforms=np.zeros((0, 4, 4)), size=20.0, labels=None,
                 max_labels=MAX_LABELS, line_width=3.0, dashed=False):
        self.node = coin.SoAnnotation()
        self.node.setName("ThreePlanesTriads")
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        style = coin.SoDrawStyle()
        style.lineWidth = line_width
        if dashed:
            style.linePattern = 0xF0F0
        self._coords = coin.SoCoordinate3()
        for child in (light, style, self._coords):
            self.node.addChild(child)
        self._lines = []
        for colour in AXIS_COLOURS:
            base = coin.SoBaseColor()
            base.rgb = colour
            lines = coin.SoIndexedLineSet()
            self.node.addChild(base)
            self.node.addChild(lines)
            self._lines.append(lines)
        self._text = coin.SoSeparator()
        self.node.addChild(self._text)
        self.max_labels = int(max_labels)
        self.set_frames(transforms, size, labels)

    def __len__(self):
        return len(self.transforms)

    def set_frames(self, transforms, size=None, labels=None):
        """Draw ``transforms`` (N, 4, 4) instead, with axes of ``size`` mm and ``labels``."""
        self.transforms = np.array(transforms, float).reshape(-1, 4, 4)
        if size is not None:
            self.size = float(size)
        n = len(self.transforms)
        self.labels = None if labels is None else [str(v) for v in labels]
        # Per frame four points: the origin, then the ends of X, Y and Z.
        points = np.concatenate([self.transforms[:, None, :3, 3],
                                 self.axis_end_points()], axis=1).reshape(-1, 3)
        self._coords.point.deleteValues(0)
        if n:
            self._coords.point.setValues(0, len(points), points.tolist())
        first = 4 * np.arange(n)
        for axis, lines in enumerate(self._lines):
            # segments origin -> axis end, each closed by -1
            index = np.stack([first, first + 1 + axis, np.full(n, -1)], axis=1).ravel()
            lines.coordIndex.deleteValues(0)
            if n:
                lines.coordIndex.setValues(0, len(index), index.tolist())
        self._draw_labels()

    def _draw_labels(self):
        self._text.removeAllChildren()
        if not self.labels or len(self) > self.max_labels:
            self.labelled = False
            return
        colour = coin.SoBaseColor()
        colour.rgb = (0.1, 0.1, 0.1)
        self._text.addChild(colour)
        # SoTranslation accumulates inside the separator: each moves from the previous origin.
        previous = np.zeros(3)
        for origin, label in zip(self.transforms[:, :3, 3], self.labels):
            move = coin.SoTranslation()
            move.translation.setValue(*(origin - previous).tolist())
            text = coin.SoText2()
            text.string.setValue(label)
            self._text.addChild(move)
            self._text.addChild(text)
            previous = origin
        self.labelled = True

    def axis_end_points(self):
        """Ends of the X, Y, Z lines in the scene's frame (mm), shape (N, 3, 3)."""
        return (self.transforms[:, None, :3, 3]
                + self.size * np.swapaxes(self.transforms[:, :3, :3], 1, 2))


class Arrow:
    """A line from ``point`` along ``direction`` (a face's outward normal), in ``colour``."""

    def __init__(self, point, direction, length=20.0, colour=(1.0, 0.8, 0.0), line_width=3.0):
        self.node = coin.SoAnnotation()
        self.node.setName("ThreePlanesArrow")
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        style = coin.SoDrawStyle()
        style.lineWidth = line_width
        style.pointSize = 3 * line_width
        base = coin.SoBaseColor()
        base.rgb = colour
        start = np.asarray(point, float)
        end = start + length * np.asarray(direction, float) / np.linalg.norm(direction)
        coords = coin.SoCoordinate3()
        coords.point.setValues(0, 2, [start.tolist(), end.tolist()])
        lines = coin.SoLineSet()
        lines.numVertices.setValue(2)
        dot = coin.SoPointSet()
        dot.numPoints = 1
        for child in (light, style, base, coords, lines, dot):
            self.node.addChild(child)
        self.end = end


class Markers:
    """Probe points as screen-size markers: ``node`` is an ``SoSeparator``."""

    def __init__(self, points=(), colour=(1.0, 0.5, 0.0), size=7):
        self.node = coin.SoAnnotation()
        self.node.setName("ThreePlanesMarkers")
        base = coin.SoBaseColor()
        base.rgb = colour
        self._coords = coin.SoCoordinate3()
        self._markers = coin.SoMarkerSet()
        self._markers.markerIndex = getattr(coin.SoMarkerSet, MARKERS.get(int(size), MARKERS[7]))
        self.node.addChild(base)
        self.node.addChild(self._coords)
        self.node.addChild(self._markers)
        self.set_points(points)

    def set_points(self, points):
        points = np.asarray(points, float).reshape(-1, 3)
        self.points = points
        self._coords.point.deleteValues(0)
        if len(points):
            self._coords.point.setValues(0, len(points), points.tolist())
        self._markers.numPoints = len(points)


class Legend:
    """What the overlays mean, written in a corner of the 3D view: ``node`` is an
    ``SoSeparator`` with a camera of its own (the screen's -1..1 square), ``lines`` the
    texts drawn top-down as ``(text, colour)``.

    Its bounding box is ignored (where Coin can), so that View fit frames the model only.
    """

    def __init__(self, lines, corner=(-0.97, 0.92), spacing=0.07):
        self.lines = list(lines)
        self.node = coin.SoSeparator()
        self.node.setName("ThreePlanesLegend")
        if hasattr(self.node, "boundingBoxIgnoring"):
            self.node.boundingBoxIgnoring = True
        camera = coin.SoOrthographicCamera()
        camera.viewportMapping = coin.SoCamera.LEAVE_ALONE
        camera.height = 2.0
        camera.position = (0.0, 0.0, 1.0)
        self.node.addChild(camera)
        annotation = coin.SoAnnotation()
        self.node.addChild(annotation)
        for k, (text, colour) in enumerate(self.lines):
            line = coin.SoSeparator()
            base = coin.SoBaseColor()
            base.rgb = colour
            where = coin.SoTranslation()
            where.translation = (corner[0], corner[1] - k * spacing, 0.0)
            words = coin.SoText2()
            words.string = text
            for child in (base, where, words):
                line.addChild(child)
            annotation.addChild(line)


class Switch:
    """An ``SoSwitch`` whose children are shown all together or not at all."""

    def __init__(self, visible=True):
        self.node = coin.SoSwitch()
        self.set_visible(visible)

    def add(self, child):
        self.node.addChild(child.node if hasattr(child, "node") else child)

    def clear(self):
        self.node.removeAllChildren()

    def set_visible(self, visible):
        self.node.whichChild = coin.SO_SWITCH_ALL if visible else coin.SO_SWITCH_NONE

    @property
    def visible(self):
        return self.node.whichChild.getValue() == coin.SO_SWITCH_ALL


class ViewOverlay:
    """A switch hung directly in a 3D view's scene graph (panels' temporary drawings)."""

    def __init__(self, view):
        self.view = view
        self.switch = Switch(visible=True)
        self.view.getSceneGraph().addChild(self.switch.node)

    def add(self, child):
        self.switch.add(child)

    def clear(self):
        self.switch.clear()

    def remove(self):
        if self.view is not None:
            self.view.getSceneGraph().removeChild(self.switch.node)
            self.view = None
