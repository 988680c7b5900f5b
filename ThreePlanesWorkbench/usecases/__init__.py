"""Use cases: the jobs the command line, the document layer and the GUI share.

Each takes file names and options, does the whole job by the engine, formats
and motion layers, follows the output rules of :mod:`.outputs` and returns the
results with their diagnostics (``core.diagnostics``); the interfaces parse
their input, call one, and show what it returns.

- :mod:`.outputs`        the output rules: no output is an input, every output is
                         checked before the work, all outputs or none
- :mod:`.campaign`       read a campaign's probe points; calibrate a campaign
- :mod:`.calibration_summary` a calibration's outcome in one line
- :mod:`.plan`           plan measurement poses to files (the plan command's, the
                         Drive the robot panel's); :mod:`.plan_prediction_words`
                         what a plan predicts in the panel's words
- :mod:`.verify`         the paper's verification from measured points
- :mod:`.session`        plan a session from files; export a session journal
- :mod:`.calibration_pose_errors` a calibration's fit residuals at its own poses
- :mod:`.result_export`  a Result's parameters JSON and HTML report written to a folder
- :mod:`.session_files`  the names of a session's journal and plan files
- :mod:`.results_content` what the results view shows: Table I with units, Table II, the
                         figures, the identifiability report with the poses that would
                         help (``engine.plan.pose_advice``)
- :mod:`.identifiability_words` that report in plain words: what the poses cannot
                         determine, the least precise parameters, the poses that would help
- :mod:`.drive`          drive the robot: connect, move, stop, run or resume a
                         journaled session pose by pose (the command line's and
                         the panel's one loop)
- :mod:`.cmm_source`     where a session's probe points come from (--cmm kinds,
                         a live CMM over I++ DME)
- :mod:`.parameter_files` the robot's parameters and a calibration's result as JSON files
- :mod:`.simulated_campaign` a campaign measured on the digital twin written as the SPEC's files
"""
