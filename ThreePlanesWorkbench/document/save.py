"""Saving documents made headless so that FreeCAD's GUI shows them.

FreeCAD 0.20 opens a document that has no ``GuiDocument.xml`` (every file
saved by ``freecadcmd`` or by a plain Python script) with all its objects
hidden, whatever their ``Visibility``. :func:`save_document` saves the
document and, when no GUI runs, adds a ``GuiDocument.xml`` that carries each
object's visibility (origins hidden, as the GUI does), so ``make demo``'s
document opens showing the robot.
"""

import os
import tempfile
import zipfile
from xml.sax.saxutils import quoteattr

import FreeCAD

from ThreePlanesWorkbench.formats.atomic import ordinary_mode

#: Objects the GUI keeps hidden: the origin of every App::Part and its axes and planes.
HIDDEN_TYPES = ("App::Origin", "App::Line", "App::Plane")


def save_document(doc, path):
    """Save ``doc`` as ``path`` (FCStd); headless, with the view data the GUI needs."""
    doc.saveAs(path)
    if not FreeCAD.GuiUp:
        add_view_data(path, {o.Name: bool(o.Visibility) and o.TypeId not in HIDDEN_TYPES
                             for o in doc.Objects})


def gui_document_xml(visibility):
    """A minimal ``GuiDocument.xml``: the ``Visibility`` of each object ``{name: bool}``."""
    entries = []
    for name, visible in visibility.items():
        entries.append(
            f"        <ViewProvider name={quoteattr(name)} expanded=\"0\">\n"
            f"            <Properties Count=\"1\">\n"
            f"                <Property name=\"Visibility\" type=\"App::PropertyBool\">\n"
            f"                    <Bool value=\"{'true' if visible else 'false'}\"/>\n"
            f"                </Property>\n"
            f"            </Properties>\n"
            f"        </ViewProvider>\n")
    return ("<?xml version='1.0' encoding='utf-8'?>\n<Document SchemaVersion=\"1\">\n"
            f"    <ViewProviderData Count=\"{len(entries)}\">\n{''.join(entries)}"
            "    </ViewProviderData>\n    <Camera settings=\"\"/>\n</Document>\n")


def add_view_data(path, visibility):
    """Rewrite the FCStd at ``path`` with a ``GuiDocument.xml`` (atomically, by rename)."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".FCStd", dir=folder)
    os.close(fd)
    try:
        with zipfile.ZipFile(path) as source, zipfile.ZipFile(tmp, "w",
                                                               zipfile.ZIP_DEFLATED) as out:
            for item in source.infolist():
                if item.filename != "GuiDocument.xml":
                    out.writestr(item, source.read(item.filename))
            out.writestr("GuiDocument.xml", gui_document_xml(visibility))
        os.chmod(tmp, ordinary_mode())  # mkstemp made it 0600, unlike every other output
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
