"""Atomic file writes: a file is either the old one or the complete new one.

Also the two checks every command makes on its outputs before it computes
anything (:func:`check_not_input`, :func:`check_writable`) and the
all-or-none writing of a command's several outputs (:func:`all_or_none`).
"""

import contextlib
import errno
import os
import re
import shutil
import stat
import tempfile
import threading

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


#: Links to an open file descriptor: ``/dev/stdout`` -> ``/proc/self/fd/1`` -> the file.
_DESCRIPTOR_LINK = re.compile(r"/(proc/(self|\d+)|dev)/fd/\d+")


def _is_device(path):
    """Whether ``path`` is written into rather than replaced: an existing device or
    pipe, or a link to an open descriptor (``/dev/stdout`` when the standard
    output is a regular file: replacing it would replace the link ``/dev/stdout``)."""
    if os.path.isdir(path) or not os.path.exists(path):
        return False
    if not os.path.isfile(path):
        return True
    hop = os.path.abspath(path)
    for _ in range(40):  # the kernel's own limit on links followed
        if _DESCRIPTOR_LINK.fullmatch(hop):
            return True
        if not os.path.islink(hop):
            return False
        hop = os.path.normpath(os.path.join(os.path.dirname(hop), os.readlink(hop)))
    return False


def _same_file(a, b):
    """Whether ``a`` and ``b`` name one file: the same inode when both exist (hard
    links and symbolic links count), else the same normalised real path."""
    if os.path.exists(a) and os.path.exists(b):
        return os.path.samefile(a, b)
    return os.path.realpath(a) == os.path.realpath(b)


def check_not_input(outputs, inputs, folder_reads=None):
    """Raise :class:`InputError` if an output would overwrite one of the inputs.

    ``outputs`` are the file paths a command will write (``None`` entries are
    options not given), ``inputs`` the files and folders it reads. An output
    clashes with an input file that is the same file (:func:`os.path.samefile`
    when both exist, so hard links and symbolic links count; else the same
    normalised real path). An input folder counts as each file in it the
    reader takes, ``folder_reads(name)`` (the reader's rule; default: every
    name), links to files elsewhere included; and an output written directly
    into it under such a name clashes whether or not it exists yet: it would
    become one of the inputs of the next run.
    Two outputs that are the same file clash too (the second would replace
    the first). A device or pipe output (``/dev/stdout``) never clashes: it is
    written into, nothing is replaced.

    The message names the output and the input; nothing is read or written.
    Call it before any computation, with every output and every input.
    """
    outputs = [o for o in outputs if o]
    reads = folder_reads or (lambda name: True)
    files, folders = [], []
    for inp in (i for i in inputs if i):
        if os.path.isdir(inp):
            folders.append(inp)
            # the folder's files the reader takes (links to files elsewhere included)
            try:
                names = sorted(os.listdir(inp))
            except OSError:  # unreadable: the reader says so, with its own message
                names = []
            files += [(os.path.join(inp, n), inp) for n in names
                      if reads(n) and os.path.isfile(os.path.join(inp, n))]
        else:
            files.append((inp, None))
    for n, out in enumerate(outputs):
        if os.path.isdir(out) or _is_device(out):
            continue  # a folder is refused by check_writable; a device replaces nothing
        for inp, folder in files:
            if _same_file(out, inp):
                read = f" (read from the folder {folder})" if folder else ""
                raise InputError(f"this output is the input {inp}{read}: writing it would "
                                 f"destroy the input; choose another output", file=out)
        for folder in folders:
            if (_same_file(os.path.dirname(os.path.abspath(out)), folder)
                    and reads(os.path.basename(out))):
                raise InputError(f"this output would go into the input folder {folder} "
                                 f"and be read as one of its input files: choose "
                                 f"another output", file=out)
        for other in outputs[:n]:
            if _same_file(out, other):
                raise InputError(f"this output is also the output {other}: give two "
                                 f"different files", file=out)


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
    # A device or a pipe (/dev/null, /dev/stdout, a FIFO): written into. Renaming a
    # temporary file over it would replace the device itself (as root, /dev/null).
    # Appending: through /dev/stdout to a regular file, "wb" would truncate what the
    # command printed before.
    try:
        with open(path, "ab") as f:
            f.write(data)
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
    if _is_device(path):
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
        self.devices = {}  # path -> data, written when the block ends
        self.folders = []  # staging folders of stage(), removed at the end

    def write(self, path, data):
        if _is_device(path):
            self.devices[path] = data
            return
        self._add(path, _write_temporary(path, data))

    def stage(self, path, make):
        """Prepare ``path`` with ``make(temporary_path)``, for writers that take a path
        (FreeCAD's ``saveAs``).

        The temporary path is a new file name with ``path``'s base name in a new
        hidden folder beside ``path`` (so a writer that keeps a backup of an
        existing file finds none); it is fsync'ed after ``make``.
        """
        if os.path.isdir(path) or _is_device(path):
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
        for path, data in self.devices.items():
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
            _fsync_folder(folder)


def _fsync_folder(folder):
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
