"""The Qt style sheets of the panels' status lines: done, a warning, an error."""

OK_STYLE = "color: #106010;"
WARN_STYLE = "color: #a05000; font-weight: bold;"
ERROR_STYLE = "color: #b00000; font-weight: bold;"
