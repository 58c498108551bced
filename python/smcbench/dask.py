"""Sweeps on a Dask cluster: ``smcbench.dask.sweep(client, scenario, params, seeds, shards=N)``.

Each of the N shards (the runs with id mod N = i−1, as the CLI's ``--shard i/N``) is one task
on a ``dask.distributed.Client``; every worker runs its shard on all its cores with the GIL
released. A row depends only on its (cell, seed), so the rows are identical, bit for bit, to
those of a local ``smcbench.sweep`` — and come back in the same (cell, seed) order.

    from dask.distributed import Client, LocalCluster
    import smcbench, smcbench.dask

    client = Client(LocalCluster(n_workers=2, processes=True))
    rows = smcbench.dask.sweep(client, smcbench.Scenario.default(),
                               {"controller.beta1": (0.5, 0.95, 10)}, seeds=10, shards=8)

Workers need ``smcbench`` installed (the same version: it is checked). For plain job arrays
without Dask, use the CLI's ``smcbench sweep --shard I/N`` and ``smcbench merge``.
"""

from __future__ import annotations

import operator
from typing import Any, Iterable, Mapping, Optional, Union

import numpy as np

import smcbench as _smc

__all__ = ["sweep", "run_shard", "combine", "shard_count"]


def run_shard(
    scenario: "_smc.Scenario",
    specs: Union[Mapping[str, Any], Iterable[str]],
    seeds: int,
    index: int,
    count: int,
    threads: Optional[int] = None,
    version: Optional[str] = None,
    plant: Optional["_smc.Plant"] = None,
) -> dict:
    """One shard (``index`` of ``count``, 1-based) of a sweep, in a temporary directory on the
    worker: its rows as a plain dict of numpy arrays (the task's result). ``specs``: the
    ``params`` of ``smcbench.sweep`` (a mapping, its values typed, or ``--param`` specs)."""
    if version is not None and version != _smc.__version__:
        raise RuntimeError(
            f"smcbench {_smc.__version__} on this worker, {version} on the client: install the same version"
        )
    rows = _smc.sweep(scenario, specs, seeds=seeds, shard=(index, count), threads=threads, plant=plant)
    return dict(rows)


def combine(parts: Iterable[Mapping[str, np.ndarray]]) -> "_smc.Rows":
    """Shards' rows concatenated and sorted by (cell, seed), as a local sweep returns them."""
    parts = list(parts)
    parts = [p for p in parts if len(p.get("cell", ())) > 0] or parts[:1]
    if not parts:
        return _smc.Rows({})
    keys = list(parts[0].keys())
    cols = {k: np.concatenate([np.asarray(p[k]) for p in parts]) for k in keys}
    order = np.lexsort((cols["seed"], cols["cell"]))
    return _smc.Rows({k: v[order] for k, v in cols.items()})


def shard_count(shards: Optional[int], runs: int, workers: int) -> int:
    """The number of tasks of a sweep of ``runs`` runs: ``shards`` (an integer ≥ 1; numpy
    integers too) or, for None, two per worker; never more than ``runs`` (a task with no run
    would only cost its overhead). Raises ValueError for ``shards`` ≤ 0, TypeError for a
    non-integer."""
    if shards is None:
        n = 2 * max(1, workers)
    else:
        if isinstance(shards, bool):
            raise TypeError(f"shards = {shards!r}: allowed an integer >= 1 or None")
        try:
            n = operator.index(shards)
        except TypeError:
            raise TypeError(f"shards = {shards!r}: allowed an integer >= 1 or None") from None
        if n < 1:
            raise ValueError(f"shards = {n} is out of range: allowed an integer >= 1 or None (two per worker)")
    return max(1, min(n, runs))


def sweep(
    client: Any,
    scenario: "_smc.Scenario",
    params: Union[Mapping[str, Any], Iterable[str]],
    seeds: int = 1,
    shards: Optional[int] = None,
    threads: Optional[int] = None,
    plant: Optional["_smc.Plant"] = None,
) -> "_smc.Rows":
    """The sweep of ``smcbench.sweep(scenario, params, seeds)`` as ``shards`` tasks on the
    ``dask.distributed`` ``client``: an integer ≥ 1 (ValueError for 0 or less), at most the
    number of runs (cells × seeds; more would be empty tasks), or None for two per worker.
    ``threads``: worker threads per task (None: all cores of the worker). Returns the rows
    (``smcbench.Rows``) sorted by (cell, seed), identical to the local sweep's;
    ``rows.report["shards"]`` is the number of tasks used. ``plant``: your own plant
    (``smcbench.Plant``, pickled to the workers with its ``f``)."""
    # the grid is checked here, before any task: the same checks as the local sweep
    runs = _smc._smcbench.sweep_runs(scenario, params, seeds)
    specs = dict(params) if isinstance(params, Mapping) else list(params)
    workers = 1
    if shards is None:
        try:
            workers = len(client.scheduler_info().get("workers", {}))
        except Exception:  # pragma: no cover - a client without scheduler info
            workers = 1
    shards = shard_count(shards, runs, workers)
    futures = [
        client.submit(
            run_shard,
            scenario,
            specs,
            seeds,
            i,
            shards,
            threads,
            _smc.__version__,
            plant,
            pure=False,
        )
        for i in range(1, shards + 1)
    ]
    parts = client.gather(futures)
    rows = combine(parts)
    rows.report = {"shards": shards, "items": int(rows.nrows)}
    return rows
