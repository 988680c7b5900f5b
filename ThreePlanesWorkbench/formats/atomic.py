"""Atomic file writes: a file is either the old one or the complete new one.

Also the two checks every command makes on its outputs before it computes
anything (:func:`check_not_input`, :func:`check_writable`) and the
all-or-none writing of a command's several outputs (:func:`all_or_none`).
"""

import contextlib
import errno
import fcntl
import os
import re
import shutil
import stat
import sys
import tempfile
import threading

from ThreePlanesWorkbench.core.errors import InputError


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
    if _is_device(path):  # written into, not replaced: its own permission counts
        refusal = _device_refusal(path)
        if refusal:
            raise InputError(f"cannot write: {refusal}", file=path)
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
    try:
        longest = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        longest = 255
    # The temporary file beside it (_write_temporary) carries the name and a longer prefix.
    longest -= TEMPORARY_NAME_EXTRA
    if len(os.fsencode(os.path.basename(path))) > longest:
        raise InputError(f"cannot write: {os.strerror(errno.ENAMETOOLONG)} (more than "
                         f"{longest} bytes, the temporary file beside it needs "
                         f"{TEMPORARY_NAME_EXTRA} more)", file=path)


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


#: Links to an open file descriptor: ``/dev/stdout`` -> ``/proc/self/fd/1`` -> the file;
#: group 1 the process (``self``, ``thread-self``, a number, or none for ``/dev/fd``),
#: group 2 the descriptor.
_DESCRIPTOR_LINK = re.compile(r"/(?:proc/(self|thread-self|\d+)|dev)/fd/(\d+)")


def _descriptor_link(path):
    """The match of :data:`_DESCRIPTOR_LINK` for the descriptor link ``path`` leads
    to through its chain of symbolic links (``/dev/stdout``, a link to
    ``/proc/self/fd/1``), or None."""
    hop = os.path.abspath(path)
    for _ in range(40):  # the kernel's own limit on links followed
        found = _DESCRIPTOR_LINK.fullmatch(hop)
        if found or not os.path.islink(hop):
            return found
        hop = os.path.normpath(os.path.join(os.path.dirname(hop), os.readlink(hop)))
    return None


def _own_descriptor(path):
    """The descriptor N of this process that ``path`` names (``/dev/stdout``,
    ``/dev/stderr``, ``/dev/fd/N``, ``/proc/self/fd/N``, a link to one), or None."""
    found = _descriptor_link(path)
    if found is None or found.group(1) not in (None, "self", "thread-self",
                                               str(os.getpid())):
        return None
    return int(found.group(2))


def _is_device(path):
    """Whether ``path`` is written into rather than replaced: an existing device or
    pipe, or a link to an open descriptor (``/dev/stdout`` when the standard
    output is a regular file: replacing it would replace the link ``/dev/stdout``)."""
    if os.path.isdir(path) or not os.path.exists(path):
        return False
    return not os.path.isfile(path) or _descriptor_link(path) is not None


def _device_refusal(path):
    """Why the device or pipe ``path`` cannot be written, or None: this process's
    descriptor must be open for writing (the permission of a file behind it does
    not count), any other device needs its own write permission."""
    fd = _own_descriptor(path)
    if fd is None:
        return None if os.access(path, os.W_OK) else os.strerror(errno.EACCES)
    try:
        mode = fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE
    except OSError as exc:  # not open (any more)
        return exc.strerror
    if mode not in (os.O_WRONLY, os.O_RDWR):
        return f"descriptor {fd} is not open for writing"
    return None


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
    the first), unless both are devices or pipes: written into, one after
    the other (two tables to ``/dev/stdout``). A device or pipe output
    replaces nothing and never clashes with an input, except a link to a
    descriptor whose file is an input (``--out /dev/stdout >> points.csv``
    would append the output to the input).

    The message names the output and the input, and says "would destroy the
    input" where the rename would replace the input's own file, "(through a
    link)" where the output is the input's file through a symbolic or hard
    link; nothing is read or written.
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
    for out in outputs:
        if os.path.isdir(out):
            continue  # refused by check_writable
        device = _is_device(out)
        if not device or os.path.isfile(out):  # a device behind which a file may be
            for inp, folder in files:
                if _same_file(out, inp):
                    raise InputError(_clash(out, inp, folder, device), file=out)
        if device:
            continue
        for folder in folders:
            if (_same_file(os.path.dirname(os.path.abspath(out)), folder)
                    and reads(os.path.basename(out))):
                raise InputError(f"this output would go into the input folder {folder} "
                                 f"and be read as one of its input files: choose "
                                 f"another output", file=out)
    for n, out in enumerate(outputs):
        for other in outputs[:n]:
            if os.path.isdir(out) or os.path.isdir(other) or (_is_device(out)
                                                              and _is_device(other)):
                continue
            if _same_file(out, other):
                raise InputError(f"this output is also the output {other}: give two "
                                 f"different files", file=out)


def _clash(out, inp, folder, device):
    """The refusal of the output ``out``, the same file as the input ``inp``."""
    what = f"the input {inp}" + (f" (read from the folder {folder})" if folder else "")
    if device:
        return f"this output writes into {what}: it would change the input; choose another output"
    # os.replace replaces the directory entry the output names (a symbolic link
    # itself, not its target): the input's own file only if that is the entry.
    entry = os.path.join(os.path.realpath(os.path.dirname(os.path.abspath(out))),
                         os.path.basename(out))
    plain = os.path.normpath(os.path.abspath(out)) == os.path.normpath(os.path.abspath(inp))
    destroys = os.path.realpath(inp) == entry
    if plain or (destroys and not os.path.islink(inp)):
        return f"this output is {what}: writing it would destroy the input; choose another output"
    effect = ": writing it would destroy the input" if destroys else ""
    return f"this output is the same file as {what} (through a link){effect}; choose another output"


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
    fd = _own_descriptor(path)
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
        self.devices = []  # (path, data) in the order written, written when the block ends
        self.folders = []  # staging folders of stage(), removed at the end

    def write(self, path, data):
        if _is_device(path):  # every piece, in order: two tables to /dev/stdout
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
