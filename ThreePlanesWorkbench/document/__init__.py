"""The document layer: FreeCAD document objects (FreeCAD, no GUI; works in freecadcmd).

- :mod:`.objects`: the proxies (``ThreePlanes::Planes``, ``Session``, ``Measurement``,
  ``Result``) and the properties they keep; :mod:`.summaries`, their JSON stores in words
- :mod:`.conversions`: numpy arrays as FreeCAD vectors and placements, and back
- :mod:`.make`: the make-functions scripts and GUI commands call, one transaction each
- :mod:`.geometry`: faces, outward normals and probe points between FreeCAD and the engine
- :mod:`.cad_nominal`: nominal parameters read from a robot drawn by a naming convention
- :mod:`.robot_object`: the ``ThreePlanes::Robot`` object, the nominal bound to the CAD
  model's joints and tracks (recomputed when the model changes), and
  :mod:`.make_robot`, its make-functions
- :mod:`.demo_model`: the embedded default robot and end-effector as a CAD model
- :mod:`.save`: saving headless documents so that FreeCAD's GUI shows them
"""
