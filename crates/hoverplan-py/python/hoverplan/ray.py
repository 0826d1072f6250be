"""Planning tables of queries on a Ray cluster (``pip install "hoverplan[ray]"``).

:class:`Planner` is a callable class for ``ray.data.Dataset.map_batches``: each actor loads its
world once, then plans batches of queries with :func:`hoverplan.plan_batch`.
:func:`plan_dataset` plans a table of queries over several worlds and returns a Dataset of the
input columns plus the results (``ds.write_parquet(...)`` writes it). Plans are deterministic
(a query's plan depends only on its world, start, goal and seed), so Ray's retries of a failed
task or actor give the same rows.

For job arrays without Ray: ``hoverplan plan WORLD --queries q.csv --shard I/N``.
"""

from __future__ import annotations

import numpy as np

import hoverplan as _hp

#: The query columns a batch must have (``seed`` may be absent: the scenario's seed).
QUERY_COLUMNS = ("sx", "sy", "sz", "gx", "gy", "gz")
#: The columns the planner adds.
RESULT_COLUMNS = ("status", "message", "total_s", "iterations", "controls", "states")


def _columns(batch):
    """A batch as a dict of numpy arrays (from a dict, a pandas DataFrame or a pyarrow Table)."""
    if isinstance(batch, dict):
        return {k: np.asarray(v) for k, v in batch.items()}
    if hasattr(batch, "to_pydict") and not hasattr(batch, "iloc"):  # pyarrow.Table
        batch = batch.to_pandas()
    if hasattr(batch, "columns"):  # pandas.DataFrame
        return {str(k): batch[k].to_numpy() for k in batch.columns}
    raise TypeError(f"cannot plan a batch of type {type(batch).__name__}; give a dict of columns or a DataFrame")


def _queries(cols):
    missing = [c for c in QUERY_COLUMNS if c not in cols]
    if missing:
        raise _hp.QueryError(
            f"the batch has no column {missing[0]!r} (expected sx, sy, sz, gx, gy, gz[, seed]; got {sorted(cols)})"
        )
    q = np.stack([np.asarray(cols[c], dtype=np.float64) for c in QUERY_COLUMNS], axis=1)
    seeds = None
    if "seed" in cols:
        seeds = np.asarray(cols["seed"])
        if seeds.size and seeds.dtype.kind not in "iu":
            raise _hp.QueryError(f"column 'seed' must hold integers, got dtype {seeds.dtype}")
        seeds = seeds.astype(np.int64)
    return q, seeds


def _results(b):
    """A BatchResult as result columns (writable copies, as Ray's blocks want)."""
    return {
        "status": np.array(b.status, dtype=object),
        "message": np.array([m if m is not None else "" for m in b.message], dtype=object),
        "total_s": np.array(b.total_s),
        "iterations": np.array(b.iterations, dtype=np.int64),
        "controls": np.array(b.controls),
        "states": np.array(b.states),
    }


class Planner:
    """A callable for ``Dataset.map_batches`` that plans on one world, loaded once per actor.

    ``Planner(scenario_path)`` takes a scenario file or built-in name (or a :class:`hoverplan.Scenario`,
    which pickles with its mesh). Called on a batch with columns ``sx, sy, sz, gx, gy, gz`` and
    optionally ``seed``, it returns the same batch (every column kept) with ``status``,
    ``message``, ``total_s``, ``iterations``, ``controls`` (n, N, 3) and ``states`` (n, N+1, 10)
    added. ``threads`` is the worker threads per call (default 1: Ray runs one actor per CPU).

    Example::

        ds = ray.data.from_pandas(df)
        out = ds.map_batches(Planner, fn_constructor_args=("worlds/maze.toml",),
                             compute=ray.data.ActorPoolStrategy(size=4))
    """

    def __init__(self, scenario_path, threads=1):
        if isinstance(scenario_path, _hp.Scenario):
            self.scenario = scenario_path
        else:
            self.scenario = _hp.Scenario.load(scenario_path)
        self.threads = threads

    def __call__(self, batch):
        cols = _columns(batch)
        q, seeds = _queries(cols)
        b = _hp.plan_batch(self.scenario, q, seeds=seeds, threads=self.threads)
        cols.update(_results(b))
        return cols


class _WorldsPlanner:
    """Planner over several worlds: each batch row names its world by index (column ``world``);
    each world is loaded once per actor, on first use."""

    def __init__(self, worlds, threads=1):
        self.worlds = list(worlds)
        self.threads = threads
        self.planners = {}

    def _planner(self, w):
        if w not in self.planners:
            self.planners[w] = Planner(self.worlds[w], threads=self.threads)
        return self.planners[w]

    def __call__(self, batch):
        cols = _columns(batch)
        n = len(next(iter(cols.values()))) if cols else 0
        world = np.asarray(cols["world"]) if "world" in cols else np.zeros(n, dtype=np.int64)
        out = {k: v for k, v in cols.items()}
        parts = {}
        for w in np.unique(world):
            w = int(w)
            if not 0 <= w < len(self.worlds):
                raise _hp.QueryError(f"world = {w}: not an index into the {len(self.worlds)} worlds")
            rows = np.nonzero(world == w)[0]
            parts[w] = (rows, self._planner(w)({k: v[rows] for k, v in cols.items()}))
        for key in RESULT_COLUMNS:
            values = [p[key] for _, p in parts.values()]
            shapes = {v.shape[1:] for v in values}
            if len(shapes) <= 1 and values:
                col = np.empty((n,) + values[0].shape[1:], dtype=values[0].dtype)
            else:  # worlds with different N: one array per row
                col = np.empty(n, dtype=object)
            for rows, p in parts.values():
                if col.dtype == object and p[key].ndim > 1:
                    for i, r in enumerate(rows):
                        col[r] = p[key][i]
                else:
                    col[rows] = p[key]
            out[key] = col
        return out


def plan_dataset(worlds, queries, *, threads=1, concurrency=None, batch_size=64):
    """Plans a table of queries over several worlds on Ray; returns a ``ray.data.Dataset``.

    ``worlds`` is a list of scenario paths or built-in names (or Scenarios). ``queries`` is a
    dict of equal-length columns, a pandas DataFrame or a Ray Dataset with columns ``sx, sy, sz,
    gx, gy, gz, seed`` and ``world`` (an index into ``worlds``; optional when there is one
    world); other columns are carried through. The result has the input columns plus
    ``status``, ``message``, ``total_s``, ``iterations``, ``controls`` and ``states`` (row order
    is not guaranteed: carry an id column to join on). ``concurrency`` is the number of actors
    (default: one per CPU of the cluster), ``batch_size`` the queries per call.
    """
    import ray

    worlds = list(worlds)
    if not worlds:
        raise _hp.QueryError("plan_dataset needs at least one world")
    if isinstance(queries, ray.data.Dataset):
        ds = queries
        columns = ds.columns()
    else:
        cols = _columns(queries)
        columns = list(cols)
        lengths = {len(v) for v in cols.values()}
        if len(lengths) > 1:
            raise _hp.QueryError(f"the query columns have different lengths {sorted(lengths)}")
        import pandas as pd

        ds = ray.data.from_pandas(pd.DataFrame(cols))
    if "world" not in columns and len(worlds) > 1:
        raise _hp.QueryError(f"the queries have no column 'world' (an index into the {len(worlds)} worlds)")
    if concurrency is None:
        concurrency = max(1, int(ray.cluster_resources().get("CPU", 1)))
    return ds.map_batches(
        _WorldsPlanner,
        fn_constructor_args=(worlds,),
        fn_constructor_kwargs={"threads": threads},
        batch_size=batch_size,
        batch_format="numpy",
        compute=ray.data.ActorPoolStrategy(size=concurrency),
    )
