"""Which poses to measure: the full method's Jacobian for poses not yet measured,
the planner, the poses' order for the drive model, a further pose advised.
"""
