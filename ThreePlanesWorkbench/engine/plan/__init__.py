"""Which poses to measure: the workspace and its candidate poses, the full method's
Jacobian for poses not yet measured, the D- and I-optimal exchange, the planner, the
poses' order for the drive model, a further pose advised.
"""
