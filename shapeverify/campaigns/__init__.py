"""Campaigns: :mod:`.runner` (keyed tasks on one runner interface — serial, process pool,
Dask — streamed to disk and resumable) and :mod:`.falsify` (falsification campaigns over
scenario perturbations, shrinking and replay)."""
