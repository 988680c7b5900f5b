"""The whole calibration: measured poses paired with motor displacements, inputs
checked and the faulty one named, a method run, a model beyond the geometry
chosen and checked, the accuracy predicted.
"""
