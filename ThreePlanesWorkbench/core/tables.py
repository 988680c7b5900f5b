"""A table of poses as read: pose numbers and values, with the line each row came from."""

#: The largest pose number a table, a file name or an option gives (0 is home): the
#: bound keeps pose numbers in a C int.
MAX_POSE = 2 ** 31 - 1


class PoseTable(tuple):
    """``(pose_numbers (n,), values (n, m))``, as the table readers return them.

    It unpacks as that pair. ``source`` is the file and ``lines`` maps each pose
    number to the 1-based line of its row, so that a message about a row found
    bad later (an unreachable pose, displacements no pose closes) names that
    line without the file being read again.
    """

    def __new__(cls, poses, values, source=None, lines=None):
        table = super().__new__(cls, (poses, values))
        table.source = source
        table.lines = dict(lines or {})
        return table


def row_lines(table):
    """``{pose: line}`` of a :class:`PoseTable`; ``{}`` for rows of no file (a dict, arrays)."""
    return table.lines if isinstance(table, PoseTable) else {}
