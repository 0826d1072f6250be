"""hoverplan: dynamically feasible, collision-free quadrotor trajectories through triangle-mesh
worlds (a probabilistic roadmap, then a multiple-shooting NLP; after Bouffard & Waslander 2009).

The planning is the Rust library's own (the functions ``hoverplan plan`` calls), so a plan made
here is the CLI's plan, bit for bit::

    import hoverplan as hp
    sc = hp.Scenario.load("simple")          # a built-in name or a .toml/.json scenario file
    p = hp.plan(sc, seed=1)                  # releases the GIL while it plans
    p.status, p.controls.shape               # 'success', (N, 3)
    hp.verify(p, sc).safe                    # the CLI's independent verification

Bad input raises a :class:`HoverplanError` subclass (also a ``ValueError``) with the CLI's
message; unreadable files raise ``OSError``. A failed plan is a status, not an exception.
``hoverplan.ray`` (extra ``hoverplan[ray]``) plans tables of queries on a Ray cluster.
"""

from __future__ import annotations

import numpy as _np

from . import _hoverplan
from ._hoverplan import (
    BatchResult,
    HoverplanError,
    MeshError,
    Plan,
    PlanFileError,
    QueryError,
    Scenario,
    ScenarioError,
    VerifyResult,
    __version__,
    builtin_names,
    load_plan,
    verify,
)

__all__ = [
    "BatchResult",
    "HoverplanError",
    "MeshError",
    "Plan",
    "PlanFileError",
    "QueryError",
    "Scenario",
    "ScenarioError",
    "VerifyResult",
    "__version__",
    "builtin_names",
    "load_plan",
    "plan",
    "plan_batch",
    "verify",
]

plan = _hoverplan.plan


def _as_float_array(a, what, error):
    try:
        arr = _np.asarray(a, dtype=_np.float64)
    except (TypeError, ValueError) as e:
        raise error(f"{what}: not an array of numbers ({e})") from None
    return _np.ascontiguousarray(arr)


def _as_int_array(a, what, error):
    arr = _np.asarray(a)
    if arr.size and arr.dtype.kind not in "iu":
        raise error(f"{what}: must be integers, got dtype {arr.dtype}")
    if arr.dtype.kind == "u" and arr.size and arr.max() > _np.iinfo(_np.int64).max:
        raise error(f"{what}: {arr.max()} is too large")
    return _np.ascontiguousarray(arr, dtype=_np.int64)


def plan_batch(scenario, queries, seeds=None, threads=None):
    """plan_batch(scenario, queries, seeds=None, threads=None) -> BatchResult

    Plans every row of ``queries`` (n, 6) — ``sx sy sz gx gy gz`` — on ``scenario``'s world,
    each on the roadmap of its seed (``seeds``: (n,) integers or one integer; default the
    scenario's), in parallel on ``threads`` workers (default: all cores), with the GIL released.
    Each row's plan is the one ``hoverplan plan --queries`` makes for it. A bad row (not finite,
    outside the box, too close to the mesh, a negative seed) is status ``invalid``, never an
    exception; arrays of the wrong shape raise QueryError.
    """
    q = _as_float_array(queries, "queries", QueryError)
    if q.ndim != 2 or q.shape[1:] != (6,):
        raise QueryError(f"queries must have shape (n, 6) (sx, sy, sz, gx, gy, gz), got {q.shape}")
    s = None
    if seeds is not None:
        if _np.ndim(seeds) == 0:
            seeds = _np.full(len(q), seeds)
        s = _as_int_array(seeds, "seeds", QueryError)
        if s.ndim != 1 or len(s) != len(q):
            raise QueryError(f"seeds must have shape ({len(q)},) (one per query), got {s.shape}")
    return _hoverplan.plan_batch(scenario, q, s, threads)


def _scenario_from_state(*state):
    return Scenario._from_state(*state)


def _plan_from_state(*state):
    return Plan._from_state(*state)


def _batch_from_state(*state):
    return BatchResult._from_state(*state)
