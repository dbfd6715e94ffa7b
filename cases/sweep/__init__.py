"""Parameter sweeps: one base case, a design over some of its keys, many runs on Dask.

* :mod:`cases.sweep.schema` — the sweep file's TOML schema, :class:`SweepError`, the validated
  :class:`Sweep` and its :class:`RunSpec`;
* :mod:`cases.sweep.load` — :func:`load_sweep` / :func:`parse_sweep`: read and validate a sweep
  file, and refuse a design whose runs the case schema rejects, before anything runs;
* :mod:`cases.sweep.designs` — the designs (full grid, uniform, LHS, list, adaptive) and their runs;
* :mod:`cases.sweep.execution` — one run (:func:`execute_run`), a batch of runs on one runner
  (:func:`run_specs`, :class:`Runner`: Dask or serial, resume, retries, checks), the sweep
  (:func:`run_sweep`) and its records;
* :mod:`cases.sweep.adaptive` — an adaptive design's Kriging rounds, each a batch of sweep runs;
* :mod:`cases.sweep.tables` — the results tables (CSV, HDF5) and the surrogate's CSV.
"""
