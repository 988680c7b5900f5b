"""Atomic file writes: a file is either the old one or the complete new one."""

import os
import tempfile


def write_text_atomic(path, text, encoding="utf-8"):
    """Write ``text`` to ``path`` through a temporary file in the same folder.

    The data is flushed and fsync'ed before the rename, so a crash leaves
    either the previous file or the new one, never a truncated file.
    """
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=folder)
    try:
        with os.fdopen(fd, "w", encoding=encoding, newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp creates the file 0600; give it the mode an ordinary open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
