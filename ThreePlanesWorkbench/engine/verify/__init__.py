"""Verification of a calibration (paper section IV.B): the poses reached against
the poses desired, and their statistics.
"""
