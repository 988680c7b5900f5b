"""Use cases: the jobs the command line, the document layer and the GUI share.

Each takes file names and options, does the whole job by the engine, formats
and motion layers, follows the output rules of :mod:`.outputs` and returns the
results with their diagnostics (``core.diagnostics``); the interfaces parse
their input, call one, and show what it returns.

- :mod:`.outputs`: the output rules: no output is an input, every output is
  checked before the work, all outputs or none;
- :mod:`.parameter_files`: the robot's parameters and a calibration's result as
  JSON files;
- :mod:`.campaign_points`: a campaign's probe points read with the options every
  command shares; :mod:`.import_preview`: what an import of probe points would
  make, checked before it is made; :mod:`.pose_import_words`: what adding measured
  poses to a session says (the replace-or-add question, the undo titles);
- :mod:`.fitted_planes`: a campaign's fitted planes as table rows;
  :mod:`.measured_poses`: a campaign's measured poses (probe points -> planes ->
  frames -> poses); :mod:`.kinematics_tables`: a motors table's poses, a poses
  table's motor displacements;
- :mod:`.campaign`: calibrate a campaign and write the result;
  :mod:`.model_options`: the model's options from what a user typed;
  :mod:`.calibration_summary`: a calibration's outcome in one line;
  :mod:`.calibration_pose_errors`: its fit residuals at its own poses;
  :mod:`.measured_calibration`: calibrate measured poses (the panel's, a
  session's and the demo's one way);
- :mod:`.results_content`: what the results view shows (Table I with units,
  Table II, the figures, the identifiability report with the poses that would
  help, ``engine.plan.pose_advice``); :mod:`.identifiability_words`: that report
  in plain words; :mod:`.result_export`: a Result's parameters JSON and HTML
  report written to a folder;
- :mod:`.plan`: plan measurement poses to files (the plan command's, the Drive
  the robot panel's); :mod:`.plan_prediction_words`: what a plan predicts in the
  panel's words;
- :mod:`.verify`: the paper's verification from measured points;
  :mod:`.pose_rms_words`: the RMS of the six pose components in words;
- :mod:`.session_plan_files`: plan a measurement session from files (a journal's
  header); :mod:`.session_files`: the names of a session's journal and plan
  files; :mod:`.session_export`: export a session journal as the SPEC's files;
  :mod:`.overlay_frames`: the frames a session's overlay draws;
- :mod:`.connection`: connect to the robot's controller (how to reach it, its
  origin as typed); :mod:`.drive`: drive the robot: move, home, stop, run or
  resume a journaled session pose by pose (the command line's and the panel's
  one loop); :mod:`.cmm_source`: where a session's probe points come from
  (--cmm kinds, a live CMM over I++ DME);
- :mod:`.robot_definition_summary`: what is said of a robot being defined on the
  CAD model (each link's state and message);
- :mod:`.simulated_campaign`: a campaign measured on the digital twin written as
  the SPEC's files; :mod:`.twin_demo`: the demo's campaign on the twin.
"""
