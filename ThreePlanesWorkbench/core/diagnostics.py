"""Diagnostics: the oddities a metrologist wants to know of, returned with the results.

A reader or an engine function that meets something worth telling (a plane
that amplifies probe noise, a motor displacement outside its stroke, points
rejected as mis-touched) but not worth refusing appends a :class:`Diagnostic`
to the :class:`Diagnostics` its caller gave, as scipy's ``OptimizeResult``
carries its ``message``: the command line prints them as ``warning:`` lines,
the panels list them, a result object keeps them. Nothing goes through a
global channel, so two tasks running in two threads never see each other's.

A caller that gives no list (a script calling the library directly) still
hears of them: each is then issued as a :class:`ThreePlanesWarning` through
Python's :mod:`warnings`, the one channel such a caller is sure to see.

Most diagnostics are warnings (the data may be wrong). A reader that leaves something
out on purpose and loses no data (a folder's files of no known type, the project's own
tables beside the probe points) adds a *note* instead (:meth:`Diagnostics.note`): the
interfaces show it as information, not as a warning.
"""

import warnings
from dataclasses import dataclass


class ThreePlanesWarning(UserWarning):
    """A diagnostic issued to a caller that collects none (see the module docstring)."""


def location(file=None, line=None, element=None):
    """``file:line`` / ``file: element`` / ``file``, or '' when unknown."""
    where = file or ""
    if line is not None:
        where = f"{where}:{line}" if where else f"line {line}"
    if element:
        where = f"{where}: {element}" if where else element
    return where


#: the kinds of diagnostic: the data may be wrong / information, nothing was lost
WARNING, NOTE = "warning", "note"


@dataclass(frozen=True)
class Diagnostic:
    """One oddity: what it is, the file, line or XML element it comes from, and its
    ``kind`` (:data:`WARNING` or :data:`NOTE`)."""

    message: str
    file: str = None
    line: int = None
    element: str = None
    kind: str = WARNING

    def __str__(self):
        where = location(self.file, self.line, self.element)
        return f"{where}: {self.message}" if where else self.message


class Diagnostics(list):
    """The :class:`Diagnostic` objects of one task, in the order they were found.

    ``report(diagnostic)``, when given, is called as each one is added (a
    session running for hours shows them as they come).
    """

    def __init__(self, items=(), report=None):
        super().__init__(items)
        self.report = report

    def warn(self, message, file=None, line=None, element=None, kind=WARNING):
        """Add a diagnostic that names its location as an error does; one already
        there is not added again (a plane fitted twice tells its oddity once)."""
        diagnostic = Diagnostic(message, file=file, line=line, element=element, kind=kind)
        if diagnostic in self:
            return diagnostic
        self.append(diagnostic)
        if self.report is not None:
            self.report(diagnostic)
        return diagnostic

    def note(self, message, file=None, line=None, element=None):
        """Add a note: something left out on purpose, no data lost (see the module)."""
        return self.warn(message, file=file, line=line, element=element, kind=NOTE)

    def of_kind(self, kind):
        """The :class:`Diagnostic` objects of ``kind`` (:data:`WARNING` or :data:`NOTE`)."""
        return [d for d in self if d.kind == kind]

    def messages(self, kind=None):
        """The texts, ``file:line: message``; only those of ``kind`` when given."""
        return [str(d) for d in self if kind is None or d.kind == kind]


class _IssuedAsWarnings(Diagnostics):
    """For a caller that collects none: each diagnostic becomes a ThreePlanesWarning."""

    def warn(self, message, file=None, line=None, element=None, kind=WARNING):
        diagnostic = Diagnostic(message, file=file, line=line, element=element, kind=kind)
        warnings.warn(str(diagnostic), ThreePlanesWarning, stacklevel=3)
        return diagnostic


def collector(diagnostics):
    """``diagnostics`` itself, or for None a collector that issues each as a warning."""
    return _IssuedAsWarnings() if diagnostics is None else diagnostics


def gathering(diagnostics):
    """A new :class:`Diagnostics` for a result to carry, each item also passed on to
    ``diagnostics`` (issued as a warning when that is None)."""
    sink = collector(diagnostics)
    return Diagnostics(report=lambda d: sink.warn(d.message, d.file, d.line, d.element,
                                                  kind=d.kind))
