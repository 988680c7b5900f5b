"""Where a measurement session's files go: its journal and the poses planned for it.

The rules (kept out of the GUI so the fast suite tests them):

- a document has one default journal: the one used with it before in this
  FreeCAD run; else ``<document>-session.jsonl`` next to a saved document's
  file (reopening the document finds its journal to resume); else a name of
  its own, ``<document>-<UTC time>-session.jsonl``, in the user data folder's
  :data:`SESSIONS_FOLDER` (never the temporary folder, which a reboot clears,
  nor a name that documents of the same name would share);
- the plan of a journal is ``<journal stem>-poses.csv`` beside it;
- a poses file that exists is never written over: it may be the record of a
  session planned from it. A plan for such a journal goes with a new journal
  (:func:`free_journal_path`: ``<stem>-2.jsonl``, ``-3``, ...).

Paths are strings; nothing here imports FreeCAD or Qt.
"""

import os
import re
import time
from dataclasses import dataclass

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.motion.journal import read_header

#: Folder (in FreeCAD's user data folder) of the journals of documents never saved.
SESSIONS_FOLDER = os.path.join("ThreePlanes", "sessions")
JOURNAL_SUFFIX = "-session.jsonl"


def plan_path_of(journal):
    """The poses CSV planned for ``journal``: next to it, named after it."""
    return os.path.splitext(journal)[0] + "-poses.csv"


def free_journal_path(path):
    """A journal path next to ``path`` that is free, as is its plan file: ``<stem>-2.jsonl``,
    ``-3``, ... (a stem ending in ``-N`` counts on from N)."""
    stem, ext = os.path.splitext(path)
    match = re.fullmatch(r"(.*)-(\d+)", stem)
    base, number = (match.group(1), int(match.group(2)) + 1) if match else (stem, 2)
    while True:
        candidate = f"{base}-{number}{ext or '.jsonl'}"
        if not os.path.exists(candidate) and not os.path.exists(plan_path_of(candidate)):
            return candidate
        number += 1


def journals_planned_from(poses_path):
    """The journals in the folder of ``poses_path`` whose sessions were planned from it
    (their header's ``poses_file``): that file is their record and must not change."""
    poses_path = os.path.abspath(poses_path)
    folder = os.path.dirname(poses_path)
    found = []
    for name in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
        if not name.endswith(".jsonl"):
            continue
        path = os.path.join(folder, name)
        try:
            header = read_header(path)
        except InputError:
            continue  # not a journal (or unreadable): it names no poses file
        options = header.get("options")
        if isinstance(options, dict) and options.get("poses_file") == poses_path:
            found.append(path)
    return found


def default_journal_path(remembered, document_file, document_name, user_data_dir, now=None):
    """The session journal proposed for a document (see the module's rules).

    ``remembered``: the journal used with the document before in this run, or
    None/"". ``document_file``: its file ("" when never saved);
    ``document_name``: its internal name; ``user_data_dir``: FreeCAD's user
    data folder; ``now``: a ``time.struct_time`` in UTC (default: now).
    """
    if remembered:
        return remembered
    if document_file:
        return os.path.splitext(document_file)[0] + JOURNAL_SUFFIX
    folder = os.path.join(user_data_dir, SESSIONS_FOLDER)
    stamp = time.strftime("%Y%m%d-%H%M%S", now or time.gmtime())
    path = os.path.join(folder, f"{document_name}-{stamp}{JOURNAL_SUFFIX}")
    return free_journal_path(path) if os.path.exists(path) else path


def journal_path(text):
    """The journal field's text as an absolute path (InputError when empty); the default
    folder of unsaved documents (:data:`SESSIONS_FOLDER`) is made when first used."""
    path = text.strip()
    if not path:
        raise InputError("no journal path: type one or choose it with ...")
    path = os.path.abspath(path)
    folder = os.path.dirname(path)
    if not os.path.isdir(folder) and folder.endswith(SESSIONS_FOLDER):
        os.makedirs(folder, exist_ok=True)
    return path


@dataclass(frozen=True)
class PlanDestination:
    """Where a new plan goes: ``journal`` (the one it is for, maybe a new name),
    ``poses`` (its poses CSV) and ``note`` (why the journal changed, "" when it did not)."""

    journal: str
    poses: str
    note: str = ""


def plan_destination(journal):
    """Where the plan for ``journal`` goes without writing over any session's record.

    When the journal exists, or its poses file exists (the plan of a journal;
    :func:`journals_planned_from` names it when it is in the same folder), the
    plan is for a new journal (:func:`free_journal_path`) and the note says why.
    """
    plan_file = plan_path_of(journal)
    users = [journal] if os.path.exists(journal) else journals_planned_from(plan_file)
    # A poses file that exists may be the record of a journal kept elsewhere (another
    # folder, another name): it is never written over either.
    if not users and not os.path.exists(plan_file):
        return PlanDestination(journal, plan_file)
    new_journal = free_journal_path(journal)
    if not users:
        note = (f"The poses file {plan_file} exists (a session may have been planned from "
                f"it): this plan is for a new journal, {new_journal}.")
    elif users[0] != journal:
        note = (f"The journal {users[0]} exists and was planned from {plan_file}: this plan "
                f"is for a new journal, {new_journal}.")
    else:
        note = (f"The journal {journal} exists (its session was planned already): this plan "
                f"is for a new journal, {new_journal}.")
    return PlanDestination(new_journal, plan_path_of(new_journal), note)


def check_new_journal(journal, poses_path):
    """The absolute poses path a new ``journal`` is planned from (InputError when none is
    given or it is the journal itself)."""
    poses_path = poses_path.strip()
    if not poses_path:
        raise InputError("no planned poses: choose a poses CSV or Plan poses")
    poses_path = os.path.abspath(poses_path)
    if poses_path == journal:
        raise InputError("the journal cannot be the poses file", file=journal)
    return poses_path
