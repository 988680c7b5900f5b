"""Spreadsheets of the workbench's tables: cells written, shown in readable units, columns
as wide as what they show.

FreeCAD's spreadsheet shows a number with the user's number of decimals (the Units
preference, 2 by default), so a deviation of 0.0004 mm reads "0.00": such cells get a
display unit ("um": FreeCAD then shows 0.40 um) while the cell keeps its value in mm.
Columns are 100 px wide unless set, which cut "post-calibration" and "identified -
nominal": each column is set to the width of its widest shown text. The paper's Table I
and Table II are laid out here as cells (:func:`table_one_sheet_cells`,
:func:`table_two_sheet_cells`) for the sheets of a Result and a Verification
(:func:`add_sheet`).
"""

import FreeCAD
import numpy as np

#: Width (px) allowed per character: the widest advance of the digits and letters of
#: the spreadsheet view's default font (Sans Serif 9 pt measured under Xvfb on FreeCAD
#: 0.20: digits 7 px, "post-calibration" 5.8 px a character on average), rounded up.
CHARACTER_PX = 7.5
#: Room (px) for the cell's margins and the grid line.
PADDING_PX = 16
#: FreeCAD's scale of the display units used here (the unit in mm).
DISPLAY_UNITS = {"um": 1e-3, "mm": 1.0}


class Shown:
    """A number kept in a cell as ``value`` and shown in ``unit`` (a key of
    :data:`DISPLAY_UNITS`; the value is in mm)."""

    def __init__(self, value, unit):
        self.value = value
        self.unit = unit


def decimals():
    """Decimals FreeCAD shows numbers with (its Units preference)."""
    return FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Units").GetInt("Decimals", 2)


def shown_text(value, unit=None, places=None):
    """The text FreeCAD's spreadsheet shows for a cell holding ``value``."""
    if isinstance(value, str):
        return value
    places = decimals() if places is None else places
    if unit is None:
        return f"{float(value):.{places}f}"
    return f"{float(value) / DISPLAY_UNITS[unit]:.{places}f} {unit}"


def text_width(text):
    """Width (px) a column needs to show ``text`` whole."""
    return int(np.ceil(CHARACTER_PX * len(text))) + PADDING_PX


def column_name(index):
    """Spreadsheet column of a 0-based index: 0 -> A, 25 -> Z, 26 -> AA."""
    name = ""
    index += 1
    while index:
        index, rest = divmod(index - 1, 26)
        name = chr(ord("A") + rest) + name
    return name


def write_sheet(sheet, cells):
    """Write ``cells`` (rows of str, numbers or :class:`Shown`; None and NaN left empty)
    into ``sheet`` and set each column's width to its widest shown text.

    A row of one text in a table of several columns is a note: its cells are merged
    across the table, so that a long note does not widen the first column."""
    columns = max((len(row) for row in cells), default=0)
    widths = {}
    notes = []
    for r, row in enumerate(cells, start=1):
        if columns > 1 and len(row) == 1 and isinstance(row[0], str):
            sheet.set(f"A{r}", "'" + row[0])
            sheet.mergeCells(f"A{r}:{column_name(columns - 1)}{r}")
            notes.append(text_width(row[0]))
            continue
        for c, value in enumerate(row):
            unit = None
            if isinstance(value, Shown):
                value, unit = value.value, value.unit
            if value is None or (isinstance(value, float) and not np.isfinite(value)):
                continue
            address = f"{column_name(c)}{r}"
            if isinstance(value, str):
                sheet.set(address, "'" + value)  # a leading ' keeps text as text
            else:
                sheet.set(address, repr(float(value)) if isinstance(value, float)
                          else str(value))
                if unit is not None:
                    sheet.setDisplayUnit(address, unit)
            widths[c] = max(widths.get(c, 0), text_width(shown_text(value, unit)))
    # a note wider than its merged columns widens the last of them
    spare = max(notes, default=0) - sum(widths.values())
    if spare > 0 and widths:
        widths[columns - 1] = widths.get(columns - 1, 0) + spare
    for c, width in widths.items():
        sheet.setColumnWidth(column_name(c), width)
    return sheet


# -- the paper's tables -----------------------------------------------------------------
def table_one_sheet_cells(rows):
    """Table I's cells from ``report.tables.table_one_rows``: per parameter nominal,
    identified (mm; u unit-free), identified - nominal and std shown in um."""
    cells = [["link", "parameter", "nominal", "identified", "identified - nominal", "std"]]
    for link, name, nominal, identified, std, _truth in rows:
        # Deviations and std of lengths are micrometres: at FreeCAD's 2 decimals
        # their millimetres read 0.00. The direction cosines u have no unit.
        unit = None if name.startswith("u") else "um"
        cells.append([link, f"{name[0]}{link}{name[1:]}", nominal, identified,
                      Shown(identified - nominal, unit),
                      None if std is None else Shown(std, unit)])
    return cells


def table_two_sheet_cells(rows, kind):
    """Table II's cells from ``report.tables.table_two_rows`` (um, arc-minutes), with a
    note saying which poses the RMS is over: ``kind``, e.g. ``"verification poses"``."""
    cells = [["pose variable", "unit", "pre-calibration", "post-calibration"]]
    cells += [[name, "arcmin" if unit == "'" else unit, b, a] for name, unit, b, a in rows]
    cells.append([])
    cells.append([f"RMS over the {kind}"])
    return cells


def add_sheet(doc, name, label, cells):
    """A Spreadsheet with ``cells`` (:func:`write_sheet`), its columns fitted."""
    sheet = doc.addObject("Spreadsheet::Sheet", name)
    sheet.Label = label
    return write_sheet(sheet, cells)
