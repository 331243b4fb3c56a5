"""Model builders: what a model is (mesh, materials per configuration, loads, outputs).

A model builder assembles its operators once and hands frequency problems to the sweep
engine (:mod:`vibroacoustic.solve.frequency`); it runs no frequency loop of its own.
"""
