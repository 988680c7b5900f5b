"""Coin drawing of a robot's links as they are defined on the CAD model.

For each link whose features are known: a marker at the platform joint
(circle) and at the carriage joint (square), the link between them, the
track as an arrow over the stroke (from h_min to h_max, its head pointing
in the direction of positive motor displacement u) with a cross at each end
of the stroke, and the link's number next to its carriage joint. The link
being edited is drawn bright and thick, a link that fails a check red, the
others green. Everything is in the document frame {d} (mm), inside an
``SoAnnotation`` so that it shows through the solids.
"""

from dataclasses import dataclass

import numpy as np
from pivy import coin

from ThreePlanesWorkbench.engine.robot.robot_definition import track_axis

COLOURS = {"current": (1.0, 0.55, 0.0), "ok": (0.1, 0.6, 0.1), "error": (0.85, 0.05, 0.05),
           "incomplete": (0.45, 0.45, 0.45)}
#: Arrowhead length and radius as fractions of the stroke (a short stroke still shows one).
HEAD_FRACTION, HEAD_MIN_MM = 0.12, 3.0


@dataclass
class LinkSketch:
    """What is drawn of one link, in {d}: any of the parts may be None (not picked yet)."""

    number: int
    platform: np.ndarray = None
    carriage: np.ndarray = None
    stroke_ends: np.ndarray = None   # (2, 3): the carriage joint at h_min and h_max
    direction: np.ndarray = None     # (3,): u, unit
    state: str = "incomplete"


def sketch_of(number, geometry, state):
    """A :class:`LinkSketch` from an engine ``LinkGeometry`` in {d} (None: nothing known)."""
    sketch = LinkSketch(number, state=state)
    if geometry is None:
        return sketch
    sketch.platform, sketch.carriage = geometry.platform, geometry.carriage
    if np.linalg.norm(geometry.track[1] - geometry.track[0]) > 0:
        u, (lo, hi), _ = track_axis(geometry.platform, geometry.carriage, geometry.track,
                                    geometry.limits, geometry.reversed)
        sketch.direction = u
        sketch.stroke_ends = geometry.carriage + np.outer([lo, hi], u)
    return sketch


def _points(coords, points):
    coords.point.setValues(0, len(points), [list(map(float, p)) for p in points])


def _line(points, colour, width):
    group = coin.SoSeparator()
    style = coin.SoDrawStyle()
    style.lineWidth = width
    base = coin.SoBaseColor()
    base.rgb = colour
    coords = coin.SoCoordinate3()
    _points(coords, points)
    lines = coin.SoLineSet()
    lines.numVertices.setValue(len(points))
    for child in (style, base, coords, lines):
        group.addChild(child)
    return group


def _markers(points, colour, marker):
    group = coin.SoSeparator()
    base = coin.SoBaseColor()
    base.rgb = colour
    coords = coin.SoCoordinate3()
    _points(coords, points)
    markers = coin.SoMarkerSet()
    markers.markerIndex = getattr(coin.SoMarkerSet, marker)
    markers.numPoints = len(points)
    for child in (base, coords, markers):
        group.addChild(child)
    return group


def _head(tip, direction, length, colour):
    """A cone of ``length`` ending at ``tip`` along ``direction``."""
    group = coin.SoSeparator()
    base = coin.SoBaseColor()
    base.rgb = colour
    place = coin.SoTransform()
    place.translation.setValue(*map(float, tip - 0.5 * length * direction))
    place.rotation.setValue(coin.SbRotation(coin.SbVec3f(0, 1, 0),
                                            coin.SbVec3f(*map(float, direction))))
    cone = coin.SoCone()
    cone.height = float(length)
    cone.bottomRadius = float(0.35 * length)
    for child in (base, place, cone):
        group.addChild(child)
    return group


def _text(at, text, colour):
    group = coin.SoSeparator()
    base = coin.SoBaseColor()
    base.rgb = colour
    place = coin.SoTranslation()
    place.translation.setValue(*map(float, at))
    label = coin.SoText2()
    label.string.setValue(text)
    for child in (base, place, label):
        group.addChild(child)
    return group


def link_node(sketch, current=False):
    """The Coin group of one link (an ``SoSeparator``; empty when nothing is known)."""
    group = coin.SoSeparator()
    group.setName(f"ThreePlanesLink{sketch.number}")
    colour = COLOURS["current" if current else sketch.state]
    width = 4.0 if current else 2.0
    if sketch.stroke_ends is not None:
        start, end = sketch.stroke_ends
        stroke = float(np.linalg.norm(end - start))
        head = max(HEAD_FRACTION * stroke, HEAD_MIN_MM)
        # The shaft stops at the head's base; the head's tip is the stroke's end.
        group.addChild(_line([start, end - head * sketch.direction], colour, width))
        group.addChild(_head(end, sketch.direction, head, colour))
        group.addChild(_markers([start, end], colour, "CROSS_9_9"))
    if sketch.platform is not None and sketch.carriage is not None:
        group.addChild(_line([sketch.carriage, sketch.platform], colour, width / 2))
    if sketch.platform is not None:
        group.addChild(_markers([sketch.platform], colour, "CIRCLE_FILLED_9_9"))
    if sketch.carriage is not None:
        group.addChild(_markers([sketch.carriage], colour, "SQUARE_FILLED_9_9"))
        group.addChild(_text(sketch.carriage, f" {sketch.number}", colour))
    return group


class RobotDrawing:
    """All six links: ``node`` (an ``SoAnnotation``) to hang in a scene graph."""

    def __init__(self):
        self.node = coin.SoAnnotation()
        self.node.setName("ThreePlanesRobotDrawing")
        light = coin.SoLightModel()
        light.model = coin.SoLightModel.BASE_COLOR
        self.node.addChild(light)
        self._links = coin.SoSeparator()
        self.node.addChild(self._links)
        self.sketches = []

    def set_links(self, sketches, current=None):
        """Draw ``sketches`` (LinkSketch), the one numbered ``current`` highlighted."""
        self.sketches = list(sketches)
        self._links.removeAllChildren()
        for sketch in self.sketches:
            self._links.addChild(link_node(sketch, current=sketch.number == current))
