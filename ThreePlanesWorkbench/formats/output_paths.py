"""Where a command's outputs go, checked before it computes: writable, no input overwritten.

Every command checks all its outputs first (:func:`check_writable`,
:func:`check_folder`, :func:`check_not_input`), so that a refused second output
leaves no first one written; :func:`make_folder` makes an output folder so
checked. The messages are those the writes themselves would give
(``formats.atomic``).
"""

import errno
import fcntl
import os
import stat

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.atomic import TEMPORARY_NAME_EXTRA
from ThreePlanesWorkbench.formats.devices import is_device, own_descriptor


def check_writable(path):
    """Raise :class:`InputError` (the messages of ``atomic.write_bytes_atomic``) if
    ``path`` cannot be written: its folder does not exist or is not a folder,
    it is a folder itself, or no permission. Nothing is created.

    A command with several outputs checks them all first, so that a refused
    second output leaves no first one written.
    """
    if os.path.isdir(path):
        raise InputError("cannot write: it is a folder", file=path)
    if is_device(path):  # written into, not replaced: its own permission counts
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
    # The temporary file beside it (``atomic``) carries the name and a longer prefix.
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


def _device_refusal(path):
    """Why the device or pipe ``path`` cannot be written, or None: this process's
    descriptor must be open for writing (the permission of a file behind it does
    not count), any other device needs its own write permission."""
    fd = own_descriptor(path)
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
        device = is_device(out)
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
            if os.path.isdir(out) or os.path.isdir(other) or (is_device(out)
                                                              and is_device(other)):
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
