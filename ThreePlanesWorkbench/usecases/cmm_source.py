"""Where a session's probe points come from: the points source of a ``--cmm`` text, or
a live CMM over I++ DME.

``SOURCE`` texts (the command line's ``--cmm``, SPEC section 3):

- ``watch:DIR``: a new CMM file in DIR per pose (``cmm.WatchedFolder``);
- ``file:POINTS[,POINTS...]``: points imported, all poses (``cmm.ImportedPoints``);
- ``prompt``: typed in (``cmm.PromptSource``);
- ``ipp://HOST[:PORT]``: a live CMM (``ipp_source.IppSource``, :func:`open_ipp_source`);
- ``twin:SEED``: the digital twin measures (``cmm.TwinSource``).

The panel's CMM box opens its live CMM through :func:`open_ipp_source` too.
"""

import re
from dataclasses import dataclass

from ThreePlanesWorkbench.core.errors import InputError, quoted
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.motion import cmm
from ThreePlanesWorkbench.motion.ipp import DEFAULT_PORT, IppClient
from ThreePlanesWorkbench.motion.ipp_source import IppSource

#: Seconds to wait for a pose's file in a watched folder.
WATCH_TIMEOUT_S = 3600.0
#: Seconds to wait for each answer of a live CMM.
IPP_TIMEOUT_S = 60.0
KINDS = "watch:DIR, file:POINTS, prompt, ipp://HOST or twin:SEED"
#: The largest seed of ``twin:SEED`` (numpy's seeds are unsigned; simulate --seed's limit).
MAX_TWIN_SEED = 2 ** 32 - 1


@dataclass(frozen=True)
class SourceSpec:
    """A ``SOURCE`` text parsed: its ``kind``, the text after the colon (``value``) and
    the files (file:A,B) or the folder (watch:DIR) it reads (``reads``, else empty)."""

    text: str
    kind: str
    value: str
    reads: tuple

    @classmethod
    def parse(cls, text):
        kind, _, value = (text or "").partition(":")
        reads = {"file": value.split(","), "watch": [value]}.get(kind, []) if value else []
        return cls(text, kind, value, tuple(reads))


def open_ipp_source(host, port, touch_points, plan_targets, plane_map=None, clearance=None,
                    home=False, tool=None, timeout=IPP_TIMEOUT_S, log=None, confirm_clear=None,
                    on_client=None, diagnostics=None):
    """A live CMM's points source, over I++ DME at ``host``:``port``.

    The home measurement ``touch_points`` (a CMM file with i,j,k) says where to touch
    each plane; it is read before anything connects. The CMM is prepared (homed
    when ``home`` allows, ``tool`` changed to, its probe radius read) to touch
    about each of ``plan_targets`` (pose vectors, mm and degrees), ``clearance`` mm
    above the planes. ``timeout`` seconds per answer; ``log`` its traffic log;
    ``confirm_clear(text) -> bool`` asks whether to clear an error the CMM holds;
    ``on_client(client)`` is called once the client exists (to show its state,
    also when the CMM then refuses). Raises ``CmmError`` when it refuses (not
    homed, an error held).
    """
    targets = read_points(touch_points, plane_map, diagnostics=diagnostics)
    client = IppClient(host, port, timeout=timeout, log=log, confirm_clear=confirm_clear)
    if on_client is not None:
        on_client(client)
    return IppSource(client, targets, plan_targets, clearance=clearance, home=home,
                     tool=tool, diagnostics=diagnostics)


def points_source(spec, plane_map=None, timeout=None, touch_points=None, clearance=None,
                  tool=None, home=False, confirm_clear=None, log=None, plan_targets=(),
                  since=None, diagnostics=None):
    """The points source of ``spec`` (a :class:`SourceSpec`); InputError when it is
    none of :data:`KINDS` or lacks what it needs.

    ``timeout``: seconds to wait for a pose's file (watch:, default
    :data:`WATCH_TIMEOUT_S`) or for each CMM answer (ipp:, :data:`IPP_TIMEOUT_S`);
    ``since`` (POSIX seconds): a watched file written after it is new (a resumed
    session). ipp: ``touch_points``, ``clearance``, ``tool``, ``home`` as
    :func:`open_ipp_source`, with ``confirm_clear`` and ``log``.
    """
    kind, value = spec.kind, spec.value
    if kind == "watch" and spec.reads:
        return cmm.WatchedFolder(value, plane_map,
                                 timeout=WATCH_TIMEOUT_S if timeout is None else timeout,
                                 diagnostics=diagnostics, since=since)
    if kind == "file" and spec.reads:
        return cmm.ImportedPoints(list(spec.reads), plane_map, diagnostics=diagnostics)
    if kind == "prompt":
        return cmm.PromptSource(plane_map, diagnostics=diagnostics)
    if kind == "ipp":
        host, _, port = value.lstrip("/").rstrip("/").partition(":")
        if not host or (port and not port.isdigit()):
            raise InputError(f"--cmm {spec.text!r}: expected ipp://HOST[:PORT]")
        if not touch_points:
            raise InputError("--cmm ipp:// needs --touch-points (a home measurement with i,j,k)")
        return open_ipp_source(host, int(port or DEFAULT_PORT), touch_points, plan_targets,
                               plane_map, clearance=clearance, home=home, tool=tool,
                               timeout=IPP_TIMEOUT_S if timeout is None else timeout, log=log,
                               confirm_clear=confirm_clear, diagnostics=diagnostics)
    if kind == "twin":
        text = (value or "0").strip()
        # The twin's seed as simulate --seed takes it: 0 to 2^32 - 1, decimal digits.
        if not re.fullmatch(r"\d{1,10}", text) or int(text) > MAX_TWIN_SEED:
            raise InputError(f"--cmm twin:{quoted(value)[1:-1]}: the seed must be a whole "
                             f"number from 0 to {MAX_TWIN_SEED}")
        return cmm.TwinSource(make_twin(seed=int(text)))
    raise InputError(f"--cmm {spec.text!r}: expected {KINDS}")


__all__ = ["IPP_TIMEOUT_S", "KINDS", "SourceSpec", "WATCH_TIMEOUT_S", "open_ipp_source",
           "points_source"]
