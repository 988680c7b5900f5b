"""The document layer: FreeCAD document objects (FreeCAD, no GUI; works in freecadcmd).

- :mod:`.objects`: the proxies (``ThreePlanes::Planes``, ``Session``, ``Measurement``,
  ``Result``) and the properties they keep; :mod:`.summaries`, their JSON stores in words
- :mod:`.conversions`: numpy arrays as FreeCAD vectors and placements, and back
- the make-functions scripts and GUI commands call, one transaction each
  (:mod:`.changes`: the transaction, objects made with their view providers):
  :mod:`.make_planes`, :mod:`.make_session` (its nominal too), :mod:`.make_measurements`
  (a campaign's poses imported, into a new session when there is none),
  :mod:`.make_result` (a calibration's Result, its Tables I and II in :mod:`.sheets`,
  stale Results), :mod:`.calibrate_session`,
  :mod:`.make_verification`; :mod:`.make_robot` below
- :mod:`.session_contents`: what a Session holds, read for the engine;
  :mod:`.calibration_sessions`: a document's sessions found, with their measurements,
  results and calibration inputs, for the panels and commands; :mod:`.kinds`:
  objects told and found by kind; :mod:`.result_report_data` and
  :mod:`.results_view_data`: a saved Result's report and results-view content
- :mod:`.geometry`: containers, faces and outward normals between FreeCAD and the engine;
  :mod:`.measurement_points`: a Measurement's probe points for the engine, and their fit
- :mod:`.cad_nominal`: nominal parameters read from a robot drawn by a naming convention
- :mod:`.robot_object`: the ``ThreePlanes::Robot`` object, the nominal bound to the CAD
  model's joints and tracks (recomputed when the model changes); :mod:`.robot_features`,
  the features it is bound to read in {d}; :mod:`.make_robot`, its make-functions
- :mod:`.view_hook`: where the GUI gives the objects their view providers
- :mod:`.demo_model`: the embedded default robot and end-effector as a CAD model;
  :mod:`.demo_run`: the demo's document, measured on the twin, calibrated and saved
- :mod:`.save`: saving headless documents so that FreeCAD's GUI shows them
"""
