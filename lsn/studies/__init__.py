"""Shared code of the RGB-D paper's studies (``experiments/slice_height.py`` and the others).

:mod:`lsn.studies.runner` fans work out over joblib (or a Dask cluster), caches it with
joblib.Memory and shows a progress bar; :mod:`lsn.studies.rgbd` holds the simulated data
and the computations of the four studies, importable so that worker processes find them.
"""
