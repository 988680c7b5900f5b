"""Atomic file writes: a file is either the old one or the complete new one."""

import os
import tempfile

from ThreePlanesWorkbench.errors import InputError


def write_text_atomic(path, text, encoding="utf-8"):
    """Write ``text`` to ``path`` atomically (see :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode(encoding))


def write_bytes_atomic(path, data):
    """Write ``data`` to ``path`` through a temporary file in the same folder.

    The data is flushed and fsync'ed before the rename, so a crash leaves
    either the previous file or the new one, never a truncated file.

    A device or pipe (``/dev/stdout``, a FIFO) is written into directly.

    An output that cannot be written (its folder does not exist or is not a
    folder, it is a folder itself, no permission, disk full) is bad input, the
    user's ``--out``: :class:`InputError` naming ``path``, with nothing left
    behind and an existing file unchanged.
    """
    if os.path.isdir(path):
        raise InputError("cannot write: it is a folder", file=path)
    if os.path.exists(path) and not os.path.isfile(path):
        # A device or a pipe (/dev/null, /dev/stdout, a FIFO): write into it. Renaming
        # a temporary file over it would replace the device itself (as root, /dev/null).
        try:
            with open(path, "wb") as f:
                f.write(data)
        except OSError as exc:
            raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
        return
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=folder)
    except OSError as exc:
        reason = ("the folder does not exist"
                  if isinstance(exc, FileNotFoundError) else exc.strerror or str(exc))
        raise InputError(f"cannot write: {reason}", file=path) from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp creates the file 0600; give it the mode an ordinary open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
        raise
