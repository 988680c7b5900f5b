"""Atomic file writes: a file is either the old one or the complete new one.

Also the all-or-none writing of a command's several outputs
(:func:`all_or_none`). What a command checks of its outputs before it writes
them is ``formats.output_paths``.
"""

import contextlib
import os
import shutil
import sys
import tempfile
import threading

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.devices import is_device, own_descriptor


def write_text_atomic(path, text, encoding="utf-8"):
    """Write ``text`` to ``path`` atomically (see :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, text.encode(encoding))


def ordinary_mode():
    """The mode an ordinary ``open(path, "w")`` gives a new file: 0666 less the umask."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


#: What the temporary file's name adds to the output's: the ".tmp-" prefix and mkstemp's
#: eight random characters.
TEMPORARY_NAME_EXTRA = len(".tmp-") + 8


def _folder_of(path):
    return os.path.dirname(os.path.abspath(path))


def _write_temporary(path, data):
    """A fsync'ed temporary file holding ``data`` beside ``path``; its path.

    InputError naming ``path`` when it cannot be made or written (nothing left).
    """
    if os.path.isdir(path):
        raise InputError("cannot write: it is a folder", file=path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path),
                                   dir=_folder_of(path))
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
    except BaseException as exc:
        _remove(tmp)
        if isinstance(exc, OSError):
            raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
        raise
    return tmp


def _write_device(path, data):
    """Write ``data`` into the device or pipe ``path`` (InputError naming it if not).

    Renaming a temporary file over it would replace the device itself (as
    root, /dev/null). This process's own descriptor (``/dev/stdout`` and the
    like) is written through that descriptor, after what Python holds for the
    standard streams: opening it again would make a second file description
    with an offset of its own, so what the command prints next would
    overwrite the data of a standard output redirected to a file. Any other
    device or pipe is opened and appended to ("wb" would truncate a regular
    file behind another process's descriptor).
    """
    fd = own_descriptor(path)
    try:
        if fd is None:
            with open(path, "ab") as f:
                f.write(data)
            return
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None


def _remove(path):
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def write_bytes_atomic(path, data):
    """Write ``data`` to ``path`` through a temporary file in the same folder.

    The data is flushed and fsync'ed before the rename, so a crash leaves
    either the previous file or the new one, never a truncated file.

    A device or pipe (``/dev/stdout``, a FIFO) is written into directly.

    An output that cannot be written (its folder does not exist or is not a
    folder, it is a folder itself, no permission, disk full) is bad input, the
    user's ``--out``: :class:`InputError` naming ``path``, with nothing left
    behind and an existing file unchanged.

    Inside :func:`all_or_none` the file is only prepared (the temporary file
    written, a device's data held) and takes its place when the block ends.
    """
    group = getattr(_active, "group", None)
    if group is not None:
        group.write(path, data)
        return
    if is_device(path):
        _write_device(path, data)
        return
    tmp = _write_temporary(path, data)
    try:
        os.replace(tmp, path)
    except OSError as exc:
        _remove(tmp)
        raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None


#: The :class:`_Group` of the running :func:`all_or_none` block, per thread (a GUI
#: worker thread writing its own files is not drawn into another thread's block).
_active = threading.local()


class _Group:
    """The outputs of one :func:`all_or_none` block: temporary files, device data."""

    def __init__(self):
        self.files = {}    # absolute path -> (path as given, temporary file)
        self.devices = []  # (path, data) in the order written, written when the block ends
        self.folders = []  # staging folders of stage(), removed at the end

    def write(self, path, data):
        if is_device(path):  # every piece, in order: two tables to /dev/stdout
            self.devices.append((path, data))
            return
        self._add(path, _write_temporary(path, data))

    def stage(self, path, make):
        """Prepare ``path`` with ``make(temporary_path)``, for writers that take a path
        (FreeCAD's ``saveAs``).

        The temporary path is a new file name with ``path``'s base name in a new
        hidden folder beside ``path`` (so a writer that keeps a backup of an
        existing file finds none); it is fsync'ed after ``make``.
        """
        if os.path.isdir(path) or is_device(path):
            raise InputError("cannot write: it is a folder or a device, not a file", file=path)
        try:
            folder = tempfile.mkdtemp(prefix=".tmp-", dir=_folder_of(path))
        except OSError as exc:
            raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
        self.folders.append(folder)
        tmp = os.path.join(folder, os.path.basename(path))
        try:
            make(tmp)
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
            os.chmod(tmp, ordinary_mode())
        except OSError as exc:
            raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
        self._add(path, tmp)

    def _add(self, path, tmp):
        key = os.path.abspath(path)
        if key in self.files:  # written twice in the block: the last data counts
            _remove(self.files[key][1])
        self.files[key] = (path, tmp)

    def discard(self):
        for _, tmp in self.files.values():
            _remove(tmp)
        self.files.clear()
        self.devices.clear()
        self._remove_folders()

    def _remove_folders(self):
        for folder in self.folders:
            shutil.rmtree(folder, ignore_errors=True)
        self.folders.clear()

    def commit(self):
        # Devices first: their write can still fail (a full disk behind /dev/full, a
        # closed pipe) while no file has been replaced yet.
        for path, data in self.devices:
            try:
                _write_device(path, data)
            except InputError:
                self.discard()
                raise
        done = []
        items = list(self.files.values())
        for k, (path, tmp) in enumerate(items):
            try:
                os.replace(tmp, path)
            except OSError as exc:
                for _, left in items[k:]:
                    _remove(left)
                self._remove_folders()
                already = (f"; already replaced: {', '.join(done)}" if done else "")
                raise InputError(f"cannot write: {exc.strerror or exc}{already}",
                                 file=path) from None
            done.append(path)
        self._remove_folders()
        for folder in sorted({_folder_of(path) for path, _ in items}):
            fsync_folder(folder)


def fsync_folder(folder):
    """Make the renames in ``folder`` durable (best effort: not every file system can)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def all_or_none():
    """Write every output of the block, or none of them: ``with all_or_none() as group:``.

    Every :func:`write_bytes_atomic` (hence :func:`write_text_atomic` and
    every writer of this package) in the block, in this thread, writes and
    fsyncs its temporary file beside its target at once, and data for a device
    or pipe is held. When the block ends without an exception, the held device
    data is written, then each temporary file is renamed over its target, in
    the order written. If anything fails or raises before that, every
    temporary file is removed and no target has changed; a failed write is
    the :class:`InputError` naming its file (disk full, no permission, ...).
    ``group.stage(path, make)`` adds a file written by a writer that takes a
    path (see :meth:`_Group.stage`). A nested block joins the outer one.

    What is guaranteed: a failure while the outputs are written (the long
    part, where a full disk or an I/O error shows) leaves every old output as
    it was, and no temporary file. What is not: the renames are one system
    call each, and POSIX has no rename of several files at once, so a crash
    or power loss between two renames, or a rename that fails (rare once its
    temporary file is written: the target replaced by a folder meanwhile, an
    I/O error), leaves the first outputs new and the rest old; a failed rename
    says which were already replaced. Devices written cannot be taken back if
    a rename fails after them. A folder made for the outputs before the block
    stays, empty.
    """
    outer = getattr(_active, "group", None)
    if outer is not None:
        yield outer
        return
    group = _active.group = _Group()
    try:
        yield group
    except BaseException:
        _active.group = None
        group.discard()
        raise
    _active.group = None
    group.commit()


def write_files_atomic(files):
    """Write ``{path: bytes}`` all or none (see :func:`all_or_none`)."""
    with all_or_none():
        for path, data in files.items():
            write_bytes_atomic(path, data)
