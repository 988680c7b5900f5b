"""The exceptions every layer shares: bad input, and a signal that ends the process.

An :class:`InputError` is the one kind of error bad input may raise: it names the
file, the line (or XML element) and what is wrong, so that the command line can
print it as one line and exit with status 2 (SPEC.md section 3). What is odd but
not wrong is a diagnostic (:mod:`.diagnostics`). :class:`Interrupted` is the
SIGINT, SIGTERM or SIGHUP that stops whatever runs, the robot first.
"""

from ThreePlanesWorkbench.core.diagnostics import location


#: The most characters of the input an error message quotes (:func:`quoted`).
QUOTE_LIMIT = 60


def quoted(value, limit=QUOTE_LIMIT):
    """``repr(value)`` for a message, its middle cut when longer than ``limit``: a
    message quoting a 5,000-digit field or a megabyte string is one nobody reads."""
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit * 2 // 3]}...{text[-(limit // 4):]} ({len(text)} characters)"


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
        return location(self.file, self.line, self.element)

    def __str__(self):
        where = self.location()
        return f"{where}: {self.message}" if where else self.message

    def located(self, file=None, line=None, element=None):
        """Return a copy with the missing location parts filled in."""
        return InputError(self.message,
                          file=self.file or file,
                          line=self.line if self.line is not None else line,
                          element=self.element or element)


class Interrupted(KeyboardInterrupt):
    """A signal that ends the process (SIGINT, SIGTERM, SIGHUP) arrived.

    A :class:`KeyboardInterrupt`, so that every place that stops the robot on
    Ctrl-C stops it on these too; ``signum`` gives the exit status 128 + signum.
    """

    def __init__(self, signum, name):
        super().__init__(f"interrupted by {name}")
        self.signum = signum
        self.name = name
        self.message = f"interrupted by {name}"

    def __str__(self):
        return self.message
