"""Evaluation harness: MGTA and the other tracking metrics, the tracking runner,
detection caches, rerun recordings, sweeps and comparison tables.

Light on import: numpy/scipy only in :mod:`metrics`; rerun, open3d and the
plugins are imported inside the functions that need them.
"""
