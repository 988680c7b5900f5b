"""Atomic file writes: a file is either the old one or the complete new one."""

import errno
import os
import stat
import tempfile

from ThreePlanesWorkbench.errors import InputError


def write_text_atomic(path, text, encoding="utf-8"):
    """Write ``text`` to ``path`` atomically (see :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode(encoding))


def ordinary_mode():
    """The mode an ordinary ``open(path, "w")`` gives a new file: 0666 less the umask."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def check_writable(path):
    """Raise :class:`InputError` (the messages of :func:`write_bytes_atomic`) if
    ``path`` cannot be written: its folder does not exist or is not a folder,
    it is a folder itself, or no permission. Nothing is created.

    A command with several outputs checks them all first, so that a refused
    second output leaves no first one written.
    """
    if os.path.isdir(path):
        raise InputError("cannot write: it is a folder", file=path)
    if os.path.exists(path) and not os.path.isfile(path):
        if not os.access(path, os.W_OK):  # a device or pipe, written into
            raise InputError(f"cannot write: {os.strerror(errno.EACCES)}", file=path)
        return
    folder = os.path.dirname(os.path.abspath(path))
    try:
        mode = os.stat(folder).st_mode
    except FileNotFoundError:
        raise InputError("cannot write: the folder does not exist", file=path) from None
    except OSError as exc:  # a file on the way (ENOTDIR), a folder we may not enter
        raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
    if not stat.S_ISDIR(mode):
        raise InputError(f"cannot write: {os.strerror(errno.ENOTDIR)}", file=path)
    # The file is made in the folder and renamed over any old one: the folder's
    # permissions are what counts.
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"cannot write: {os.strerror(errno.EACCES)}", file=path)


def check_folder(path):
    """Raise :class:`InputError` if the output folder ``path`` cannot be used or
    made (by :func:`make_folder`): it is a file, a file is on the way to it, or
    no permission. Nothing is created."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise InputError("exists and is not a folder", file=path)
    existing = os.path.abspath(path)
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing):
        raise InputError(f"cannot make the folder: {os.strerror(errno.ENOTDIR)} "
                         f"({existing} is a file)", file=path)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"cannot make the folder: {os.strerror(errno.EACCES)}", file=path)


def make_folder(path):
    """Make the output folder ``path`` (and its parents); :class:`InputError` if it cannot be."""
    check_folder(path)
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot make the folder: {exc.strerror or exc}", file=path) from None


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
        os.chmod(tmp, ordinary_mode())
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
        raise
