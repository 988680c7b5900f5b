"""Errors and warnings shared by every layer.

An :class:`InputError` is the one kind of error bad input may raise: it names the
file, the line (or XML element) and what is wrong, so that the command line can
print it as one line and exit with status 2 (SPEC.md section 3).
"""

import warnings


class InputError(ValueError):
    """Bad user input: a file, a value or an option that cannot be used.

    Parameters
    ----------
    message : str
        What is wrong, in words a user understands.
    file : str, optional
        The file the input came from.
    line : int, optional
        1-based line number in ``file``.
    element : str, optional
        XML element or other location when there is no line (e.g. a QIF path).
    """

    def __init__(self, message, file=None, line=None, element=None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.element = element

    def location(self):
        """``file:line`` / ``file: element`` / ``file``, or '' when unknown."""
        where = self.file or ""
        if self.line is not None:
            where = f"{where}:{self.line}" if where else f"line {self.line}"
        if self.element:
            where = f"{where}: {self.element}" if where else self.element
        return where

    def __str__(self):
        where = self.location()
        return f"{where}: {self.message}" if where else self.message

    def located(self, file=None, line=None, element=None):
        """Return a copy with the missing location parts filled in."""
        return InputError(self.message,
                          file=self.file or file,
                          line=self.line if self.line is not None else line,
                          element=self.element or element)


class ThreePlanesWarning(UserWarning):
    """An oddity a metrologist wants to know of, not an error."""


def warn(message, file=None, line=None, element=None):
    """Emit a :class:`ThreePlanesWarning` that names its location like an error."""
    text = str(InputError(message, file=file, line=line, element=element))
    warnings.warn(text, ThreePlanesWarning, stacklevel=2)
