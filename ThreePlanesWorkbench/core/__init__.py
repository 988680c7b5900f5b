"""The core below every other layer: the data the engine works on and how problems are told.

- :mod:`.points`  probe points and planes of a campaign, with the file and line
                  each was read from (``PlanePoints``, ``Measurements``, ``PLANE_NAMES``)
- :mod:`.plane_map`  which CMM feature labels are alpha, beta and gamma: parsed
                  and applied
- :mod:`.errors`  :class:`~.errors.InputError`, the one error bad input raises,
                  naming file, line and problem; :class:`~.errors.Interrupted`
- :mod:`.diagnostics`  what is odd but not wrong, returned with the results
- :mod:`.tables`  a table of poses as read, with the line of each row; ``MAX_POSE``
- :mod:`.units`  the robot's six links and the unit conversions, defined once

The core imports no other layer of the package and needs numpy only.
"""
