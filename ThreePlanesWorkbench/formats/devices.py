"""Outputs written into rather than replaced: devices, pipes, this process's descriptors.

``/dev/stdout`` is a link to ``/proc/self/fd/1``: renaming a file over it would
replace the link, and opening it again would give a second file offset; so such
a path is written through its descriptor, and any other device or pipe is
written into (``formats.atomic``).
"""

import os
import re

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


def own_descriptor(path):
    """The descriptor N of this process that ``path`` names (``/dev/stdout``,
    ``/dev/stderr``, ``/dev/fd/N``, ``/proc/self/fd/N``, a link to one), or None."""
    found = _descriptor_link(path)
    if found is None or found.group(1) not in (None, "self", "thread-self",
                                               str(os.getpid())):
        return None
    return int(found.group(2))


def is_device(path):
    """Whether ``path`` is written into rather than replaced: an existing device or
    pipe, or a link to an open descriptor (``/dev/stdout`` when the standard
    output is a regular file: replacing it would replace the link ``/dev/stdout``)."""
    if os.path.isdir(path) or not os.path.exists(path):
        return False
    return not os.path.isfile(path) or _descriptor_link(path) is not None
