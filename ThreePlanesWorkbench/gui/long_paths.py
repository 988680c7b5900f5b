"""Long paths kept readable in a narrow panel (FreeCAD's default Combo View is 264 px wide)."""

#: zero-width space: a line-break opportunity that shows nothing
_BREAK = "\u200b"


def breakable(text):
    """``text`` with invisible break opportunities after path separators, so that a word-
    wrapped label can break a long path instead of being cut (a label breaks at spaces only)."""
    return text.replace("/", "/" + _BREAK).replace("\\", "\\" + _BREAK)


def show_path_end(edit):
    """Scroll a line edit to the end of its text (the file name), the whole text as tooltip.

    A path longer than the field shows its end, the part that tells files apart."""
    edit.setCursorPosition(len(edit.text()))
    if edit.text():
        edit.setToolTip(edit.text())
