"""Reports: plots and HTML of a calibration (matplotlib, no FreeCAD).

- :mod:`.tables`: the paper's Table I and Table II as rows and text
- :mod:`.plots`: per-pose error plots as the paper's Figures 4-10
- :mod:`.html`: :class:`~.html.ReportData`, :func:`~.html.write_report`,
  :func:`~.html.text_tables`
"""
