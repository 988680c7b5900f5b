"""What adding measured poses to a session says: the replace-or-add question, the undo
titles, the outcome's status line (the Drive the robot and Import panels' words).

Plain text from plain values (labels, counts, pose numbers), so that both panels say
the same thing and the fast suite tests it without FreeCAD.
"""


def poses_text(poses):
    """``"pose 3"``, ``"2 poses 3, 7"`` or ``"21 poses 0-20"`` (a run of numbers as a range)."""
    poses = sorted(poses)
    if len(poses) == 1:
        return f"pose {poses[0]}"
    if poses == list(range(poses[0], poses[-1] + 1)):
        return f"{len(poses)} poses {poses[0]}-{poses[-1]}"
    shown = ", ".join(map(str, poses[:8])) + (", ..." if len(poses) > 8 else "")
    return f"{len(poses)} poses {shown}"


#: The title of the question asked before recorded poses join a session that holds some.
ADD_RECORDED_TITLE = "Add the recorded poses"

#: The choices of that question: ``(key, button text)``.
ADD_RECORDED_CHOICES = [("replace", "Replace"), ("add", "Add")]

#: The status line when the question is cancelled.
NOT_ADDED_TEXT = "Not added: the session's measurements are unchanged."


def add_recorded_question(session_label, held_poses, stale_labels, recorded_poses, source):
    """The question asked before ``recorded_poses`` (pose numbers) join a session holding
    ``held_poses``: replace or add, what stays stale (``stale_labels``, the session's
    Results), and, when pose numbers clash, that Add would be refused and the way out
    (said before the choice; the refusal would say it after). ``source`` is the journal's
    path."""
    results = (f" and {len(stale_labels)} calibration result(s) computed from them "
               f"({', '.join(stale_labels)}), which stay (marked stale)"
               if stale_labels else "")
    clash = sorted(set(held_poses) & set(recorded_poses))
    refused = (f"\n\n{session_label} has {poses_text(clash)} "
               f"of these already: Add would be refused. Replace them, or plan and "
               f"run poses numbered after {max(held_poses)}."
               if clash else "")
    return (f"{session_label} holds {len(held_poses)} measured pose(s){results}.\n\n"
            f"Replace: its measurements become the {len(recorded_poses)} recorded poses of "
            f"{source}.\nAdd: the recorded poses join them (their pose "
            f"numbers must be new).{refused}")


def add_recorded_title(session_label, count, replace):
    """The undo title of adding ``count`` recorded poses: to a new session when
    ``session_label`` is None, else replacing or joining its measurements (the undo stack
    says what Undo takes back)."""
    if session_label is None:
        return f"New session with {count} recorded poses"
    return (f"{'Replace' if replace else 'Add'} {count} recorded poses "
            f"{'in' if replace else 'to'} {session_label}")


def add_recorded_outcome(session_label, count, total, stale_labels):
    """The status line after ``count`` recorded poses were added: the session now holds
    ``total``; when they replaced measurements that ``stale_labels`` were calibrated from,
    that those must be calibrated again. Returns ``(text, is_warning)``."""
    if stale_labels:
        return (f"{count} poses replace the measurements of {session_label}. "
                f"{', '.join(stale_labels)} was calibrated from the "
                f"replaced measurements: calibrate again.", True)
    return (f"{count} poses added to {session_label} ({total} measured poses now).", False)


def import_title(session_label, count):
    """The Import panel's undo title: ``count`` poses into an existing session, or the
    probe points into a new one (``session_label`` None)."""
    return (f"Import {count} poses into {session_label}" if session_label is not None
            else "Import probe points")
