"""Coin overlays: frame triads and probe point markers drawn over the model.

A triad is three lines from the frame's origin along its axes, X red, Y green,
Z blue, inside an ``SoAnnotation`` so it stays visible through solids. Frames
are (4, 4) homogeneous transforms in the document's frame (mm); Coin
multiplies row vectors, so the matrix goes in transposed.

Labels (pose numbers, "nominal platform frame") are :class:`ScreenLabels`: placed in
screen pixels at each redraw of the view, where the frames' origins project, so that
they do not overlap whatever the camera (:mod:`.label_layout`).
"""

import itertools
import weakref

import numpy as np
from pivy import coin

from ThreePlanesWorkbench.gui import label_layout

AXIS_COLOURS = ((0.9, 0.1, 0.1), (0.1, 0.7, 0.1), (0.15, 0.25, 0.95))  # X red, Y green, Z blue
MARKERS = {5: "CIRCLE_FILLED_5_5", 7: "CIRCLE_FILLED_7_7", 9: "CIRCLE_FILLED_9_9"}
#: Frames beyond which a TriadSet writes no labels: a 21-pose plan keeps its pose numbers,
#: a few hundred overlap into a blot.
MAX_LABELS = 30
#: Size (px) of a character of Coin's default SoText2 font, rounded up (the legend's
#: 27 characters span 188 px in FreeCAD 0.20 under Xvfb: 7 px each; 10 px high).
CHARACTER_PX = (8.0, 12.0)
#: Colour of the overlays' words: pose labels and the session legend's text.
LABEL_COLOUR = (0.1, 0.1, 0.1)
LEADER_COLOUR = (0.45, 0.45, 0.45)
LABEL_BACKGROUND = (1.0, 1.0, 0.94)
#: ScreenLabels in one document beyond which each keeps off its own lines only: the
#: cost of avoiding each other grows with their square, and so many are a crowd anyway.
CROWD = 40
#: Where a label not shown goes (px): far outside any viewport, so Coin culls its text.
OFF_SCREEN = -1.0e5


def _sb_matrix(transform):
    m = np.asarray(transform, float)
    return coin.SbMatrix(*[float(v) for v in m.T.ravel()])


class Triad:
    """One frame triad: ``node`` is an ``SoAnnotation`` to put in a scene graph."""

    def __init__(self, transform=np.eye(4), size=20.0, label="", line_width=3.0, dashed=False,
                 scene=None):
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
        self.labels = ScreenLabels(scene=scene)
        self.node.addChild(self.labels.node)
        self.node.addChild(self._matrix)
        self.node.addChild(style)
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
        if hasattr(self, "label") and hasattr(self, "size"):
            self.set_label(self.label)

    def set_size(self, size):
        self.size = float(size)
        self._scale.scaleFactor.setValue(self.size, self.size, self.size)
        if hasattr(self, "label"):
            self.set_label(self.label)

    def set_label(self, label):
        self.label = label or ""
        origin = self.transform[:3, 3]
        axes = [(origin, end) for end in self.axis_end_points()]
        self.labels.set_labels([origin] if self.label else [],
                               [self.label] if self.label else [], axes)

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
                 max_labels=MAX_LABELS, line_width=3.0, dashed=False, scene=None):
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
        self._labels = ScreenLabels(scene=scene)
        self.node.addChild(self._labels.node)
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
        self.labelled = bool(self.labels) and len(self) <= self.max_labels
        # the axes, for the labels of this set and of others to keep off
        axes = np.stack([np.repeat(self.transforms[:, None, :3, 3], 3, axis=1),
                         self.axis_end_points()], axis=2).reshape(-1, 2, 3)
        if self.labelled:
            self._labels.set_labels(self.transforms[:, :3, 3], self.labels, axes)
        else:
            self._labels.set_labels([], [], axes if len(self) <= self.max_labels else ())

    @property
    def screen_labels(self):
        """The :class:`ScreenLabels` writing the frames' labels."""
        return self._labels

    def axis_end_points(self):
        """Ends of the X, Y, Z lines in the scene's frame (mm), shape (N, 3, 3)."""
        return (self.transforms[:, None, :3, 3]
                + self.size * np.swapaxes(self.transforms[:, :3, :3], 1, 2))


def project(points, to_clip, viewport):
    """Pixels (N, 2) where ``points`` (N, 3) fall in ``viewport`` (width, height px), by
    ``to_clip`` (4, 4: the row-vector matrix from the points' coordinates to clip space)."""
    points = np.asarray(points, float).reshape(-1, 3)
    clip = np.hstack([points, np.ones((len(points), 1))]) @ to_clip
    with np.errstate(divide="ignore", invalid="ignore"):
        ndc = np.where(clip[:, 3:] > 0, clip[:, :2] / clip[:, 3:], np.nan)  # w <= 0: behind
    return (ndc + 1.0) / 2.0 * np.asarray(viewport, float)


def _layout_labels(labels, action):
    """SoCallback of a :class:`ScreenLabels` (``labels``: a weak reference to it)."""
    alive = labels()
    if alive is not None:
        alive.layout(action)


class ScreenLabels:
    """Texts at 3D anchors, placed in screen pixels where they overlap neither each other
    nor another anchor: ``node`` is an ``SoSeparator`` to put in a scene graph.

    At each render an ``SoCallback`` projects the anchors (mm, in the coordinates of the
    node's place in the graph) with the view's own camera and viewport, lays the labels
    out (:func:`label_layout.place_labels`) and moves the texts, drawn under a camera of
    their own spanning the viewport (-1..1), with a leader line from a moved label to its
    anchor. They keep off the lines ``segments`` (the axes) of every ScreenLabels of the
    same scene, and a ScreenLabels made later avoids the labels of those made before it
    (``boxes`` of the last layout, px).
    """

    _serials = itertools.count()
    _alive = weakref.WeakValueDictionary()
    #: Changes of any ScreenLabels' texts or lines, and the members of each scene as of a
    #: count of changes: ``{scene: (stamp, [weak references by serial])}``.
    _changes = 0
    _members = {}

    def __init__(self, anchors=(), texts=(), segments=(), scene=None):
        self.serial = next(ScreenLabels._serials)
        #: Labels of the same ``scene`` (a document's name: its views show them all) keep
        #: off each other's lines; None: only off their own.
        self.scene = scene
        ScreenLabels._alive[self.serial] = self
        self.node = coin.SoSeparator()
        self.node.setName("ThreePlanesLabels")
        # the texts move at each render without notifying: no cache may keep them
        self.node.renderCaching = coin.SoSeparator.OFF
        self._callback = coin.SoCallback()
        # Coin keeps the callback: a weak reference lets these labels go (and out of
        # the others' obstacles) when their drawing is dropped
        self._callback.setCallback(_layout_labels, weakref.ref(self))
        self.node.addChild(self._callback)
        screen = coin.SoSeparator()
        camera = coin.SoOrthographicCamera()
        camera.viewportMapping = coin.SoCamera.LEAVE_ALONE
        camera.height = 2.0
        camera.position = (0.0, 0.0, 1.0)
        camera.nearDistance = 0.5
        camera.farDistance = 1.5
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        leader_colour = coin.SoBaseColor()
        leader_colour.rgb = LEADER_COLOUR
        style = coin.SoDrawStyle()
        style.lineWidth = 1.0
        self._leader_points = coin.SoCoordinate3()
        self._leaders = coin.SoIndexedLineSet()
        # a pale box behind each text keeps it readable over lines it could not avoid
        # (the CAD model's edges, frames drawn by other objects)
        back_colour = coin.SoBaseColor()
        back_colour.rgb = LABEL_BACKGROUND
        self._back_points = coin.SoCoordinate3()
        self._backs = coin.SoFaceSet()
        self._texts = coin.SoSeparator()
        children = [camera, light, leader_colour, style, self._leader_points,
                    self._leaders, back_colour, self._back_points, self._backs, self._texts]
        if hasattr(coin, "SoDepthBuffer"):  # screen drawings: their order decides, not depth
            depth = coin.SoDepthBuffer()
            depth.test = False
            children.insert(1, depth)
        for child in children:
            screen.addChild(child)
        self.node.addChild(screen)
        self.set_labels(anchors, texts, segments)

    def set_labels(self, anchors, texts, segments=()):
        """Write ``texts`` at ``anchors`` (N, 3 mm) instead, off the lines ``segments``
        (M, 2, 3 mm: the axes drawn) where there is room."""
        ScreenLabels._changes += 1
        self.anchors = np.array(anchors, float).reshape(-1, 3)
        self.segments = np.array(segments, float).reshape(-1, 2, 3)
        self.texts = [str(t) for t in texts]
        self.sizes = np.array([[CHARACTER_PX[0] * len(t) + 1.0, CHARACTER_PX[1]]
                               for t in self.texts]).reshape(-1, 2)
        self._texts.removeAllChildren()
        self._moves = []
        if self.texts:
            colour = coin.SoBaseColor()
            colour.rgb = LABEL_COLOUR
            self._texts.addChild(colour)
        for text in self.texts:
            group = coin.SoSeparator()
            move = coin.SoTranslation()
            words = coin.SoText2()
            words.string.setValue(text)
            group.addChild(move)
            group.addChild(words)
            self._texts.addChild(group)
            self._moves.append(move)
        self._leaders.coordIndex.deleteValues(0)
        self._leader_points.point.deleteValues(0)
        self._back_points.point.deleteValues(0)
        self._backs.numVertices.deleteValues(0)
        self.screen_anchors = np.zeros((0, 2))
        self.model = np.eye(4)
        self.boxes = np.zeros((0, 4))
        self.shown = np.zeros(0, bool)
        self.view_key = None
        self.viewport = np.ones(2)
        self._last = None

    def layout(self, action):
        """Lay the labels out for the view ``action`` (an SoGLRenderAction) renders."""
        if not action.isOfType(coin.SoGLRenderAction.getClassTypeId()):
            return
        state = action.getState()
        volume = coin.SoViewVolumeElement.get(state)
        region = coin.SoViewportRegionElement.get(state)
        model = coin.SoModelMatrixElement.get(state)
        viewport = np.array(region.getViewportSizePixels().getValue(), float)
        # row vectors, as Coin multiplies: model matrix, then the view volume's
        self.model = np.array(model.getValue(), float)
        view = np.array(volume.getMatrix().getValue(), float)
        view_key = (tuple(viewport), np.round(view, 9).tobytes())
        self.view_key = view_key
        if self.texts:
            self.place(project(self.anchors, self.model @ view, viewport), viewport,
                       view_key, view)

    def obstacles(self, view_key, view, viewport):
        """Boxes (K, 4 px) of the labels made before these and laid out in this view, and
        the lines (M, 2, 2 px) of all in the same scene, projected by ``view`` (4, 4)."""
        boxes = []
        lines = [project(self.segments.reshape(-1, 3), self.model @ view,
                         viewport).reshape(-1, 2, 2)]
        others = self.scene_members()
        if len(others) > CROWD:  # e.g. every pose's own triad shown: each keeps to itself
            others = []
        for other in others:
            serial = other.serial
            if serial == self.serial:
                continue
            if serial < self.serial and other.view_key == view_key:
                boxes.append(other.boxes)
            if len(other.segments):
                lines.append(project(other.segments.reshape(-1, 3), other.model @ view,
                                     viewport).reshape(-1, 2, 2))
        return (np.vstack(boxes) if boxes else np.zeros((0, 4)), np.concatenate(lines))

    def scene_members(self):
        """The ScreenLabels of this scene, by serial (recounted only after a change)."""
        if self.scene is None:
            return [self]
        stamp = (ScreenLabels._changes, len(ScreenLabels._alive))
        known = ScreenLabels._members.get(self.scene)
        if known is None or known[0] != stamp:
            # weak: the cache must not keep a dropped drawing's labels alive
            members = [weakref.ref(other) for _, other in sorted(ScreenLabels._alive.items())
                       if other.scene == self.scene]
            known = ScreenLabels._members[self.scene] = (stamp, members)
        return [other for other in (ref() for ref in known[1]) if other is not None]

    def place(self, screen_anchors, viewport, view_key, view):
        """Lay the labels out for anchors at ``screen_anchors`` (N, 2 px) in ``viewport``
        of the ``view`` (4, 4: the view volume's matrix) and move the texts there (without
        notifying: this runs while Coin renders)."""
        # Laid out again only when the camera, the anchors or some labels' lines changed:
        # the others' boxes move only with the camera (cheap to test first: a frame
        # redrawn for anything else costs a comparison).
        key = (view_key, np.round(screen_anchors, 1).tobytes(), ScreenLabels._changes,
               len(ScreenLabels._alive))
        if key == self._last:
            return
        self._last = key
        avoid, lines = self.obstacles(view_key, view, viewport)
        screen_anchors = np.array(screen_anchors, float)
        # an origin off the screen (or behind the camera: not finite) has no label: pulled
        # in to the edge it would name nothing in sight
        self.shown = (np.all(np.isfinite(screen_anchors), axis=1)
                      & np.all((screen_anchors >= 0) & (screen_anchors <= viewport), axis=1))
        corners = np.full((len(self.texts), 2), OFF_SCREEN)
        corners[self.shown] = label_layout.place_labels(
            screen_anchors[self.shown], self.sizes[self.shown], viewport, avoid, lines)
        self.screen_anchors, self.view_key = screen_anchors, view_key
        self.boxes = np.hstack([corners, corners + self.sizes])
        self.viewport = np.array(viewport, float)

        def to_screen(px):  # the texts' camera spans the viewport: -1..1 both ways
            return (2.0 * np.asarray(px) / self.viewport - 1.0).tolist()
        for move, corner in zip(self._moves, corners):
            move.enableNotify(False)
            move.translation.setValue(*to_screen(corner), 0.0)
            move.enableNotify(True)
        points, index = [], []
        for anchor, corner, size in zip(self.screen_anchors[self.shown], corners[self.shown],
                                        self.sizes[self.shown]):
            end = label_layout.leader_end(anchor, corner, size)
            if np.hypot(*(end - anchor)) > label_layout.ANCHOR_PX + 1.0:
                index += [len(points), len(points) + 1, -1]
                points += [to_screen(anchor) + [0.0], to_screen(end) + [0.0]]
        # the boxes behind the texts, 1 px larger all round; the text's descent below
        # the baseline is inside its height (CHARACTER_PX)
        corners_of_boxes = []
        for x0, y0, x1, y1 in self.boxes[self.shown] + [-1.0, -3.0, 1.0, 1.0]:
            corners_of_boxes += [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        backs = [to_screen(c) + [0.0] for c in corners_of_boxes]
        nodes = (self._leader_points, self._leaders, self._back_points, self._backs)
        for node in nodes:
            node.enableNotify(False)
        self._leader_points.point.deleteValues(0)
        self._leaders.coordIndex.deleteValues(0)
        if points:
            self._leader_points.point.setValues(0, len(points), points)
            self._leaders.coordIndex.setValues(0, len(index), index)
        self._back_points.point.deleteValues(0)
        self._backs.numVertices.deleteValues(0)
        if backs:
            self._back_points.point.setValues(0, len(backs), backs)
            self._backs.numVertices.setValues(0, len(backs) // 4, [4] * (len(backs) // 4))
        for node in nodes:
            node.enableNotify(True)

    @property
    def leaders(self):
        """Leader lines drawn, as (M, 2, 2) px ends (anchor, label)."""
        points = np.array([tuple(v) for v in self._leader_points.point.getValues()]
                          ).reshape(-1, 3)[:, :2]
        return ((points + 1.0) / 2.0).reshape(-1, 2, 2) * self.viewport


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
        # camera and texts inside the annotation: drawn with it, after the frames
        annotation = coin.SoAnnotation()
        self.node.addChild(annotation)
        camera = coin.SoOrthographicCamera()
        camera.viewportMapping = coin.SoCamera.LEAVE_ALONE
        camera.height = 2.0
        camera.position = (0.0, 0.0, 1.0)
        annotation.addChild(camera)
        if hasattr(coin, "SoDepthBuffer"):
            # written over the frames: their depths are not comparable with the screen's
            depth = coin.SoDepthBuffer()
            depth.test = False
            annotation.addChild(depth)
        # a pale box behind the texts, sized in pixels at each render (the texts are)
        self.corner, self.spacing = corner, spacing
        self._callback = coin.SoCallback()
        self._callback.setCallback(_size_legend, weakref.ref(self))
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        back_colour = coin.SoBaseColor()
        back_colour.rgb = LABEL_BACKGROUND
        self._back_points = coin.SoCoordinate3()
        back = coin.SoFaceSet()
        back.numVertices.setValue(4)
        for child in (self._callback, light, back_colour, self._back_points, back):
            annotation.addChild(child)
        self.size_background((900.0, 700.0))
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

    def size_background(self, viewport):
        """Fit the box behind the texts to them in a ``viewport`` (width, height px)."""
        width, height = (float(v) for v in viewport)
        pad_x, pad_y = 2 * 4.0 / width, 2 * 4.0 / height  # 4 px, in the -1..1 square
        widest = max((len(text) for text, _ in self.lines), default=0)
        x0 = self.corner[0] - pad_x
        x1 = self.corner[0] + 2 * CHARACTER_PX[0] * widest / width + pad_x
        y1 = self.corner[1] + 2 * CHARACTER_PX[1] / height + pad_y
        y0 = self.corner[1] - (len(self.lines) - 1) * self.spacing - pad_y - 2 * 3.0 / height
        corners = [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]]
        if corners != getattr(self, "_corners", None):
            self._corners = corners
            self._back_points.enableNotify(False)  # (runs while Coin renders)
            self._back_points.point.setValues(0, 4, corners)
            self._back_points.enableNotify(True)


def _size_legend(legend, action):
    """SoCallback of a :class:`Legend` (``legend``: a weak reference to it)."""
    alive = legend()
    if alive is not None and action.isOfType(coin.SoGLRenderAction.getClassTypeId()):
        region = coin.SoViewportRegionElement.get(action.getState())
        alive.size_background(region.getViewportSizePixels().getValue())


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
