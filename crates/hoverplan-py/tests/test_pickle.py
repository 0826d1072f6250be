"""Scenario, Plan and BatchResult pickle exactly (Ray, Dask and multiprocessing need it)."""

import multiprocessing
import pickle

import numpy as np

import hoverplan as hp


def test_plan_pickles_exactly(simple):
    p = hp.plan(simple, seed=1)
    q = pickle.loads(pickle.dumps(p))
    for a in ("times", "states", "controls", "prepath", "refined_path"):
        assert np.array_equal(getattr(q, a), getattr(p, a)), a
    assert (q.status, q.seed, q.message, q.timings, q.solver) == (p.status, p.seed, p.message, p.timings, p.solver)
    assert q.to_json() == p.to_json()
    assert {k: v.tolist() for k, v in q.sample().items()} == {k: v.tolist() for k, v in p.sample().items()}


def test_scenario_pickles_with_its_mesh_and_plans_the_same(simple):
    s = pickle.loads(pickle.dumps(simple))
    assert (s.name, s.mesh_source, s.settings) == (simple.name, simple.mesh_source, simple.settings)
    assert all(np.array_equal(a, b) for a, b in zip(s.mesh(), simple.mesh()))
    assert np.array_equal(hp.plan(s, seed=2).controls, hp.plan(simple, seed=2).controls)


def test_batch_result_pickles_exactly(simple):
    b = hp.plan_batch(simple, [[2, 2, 1.5, 4, 2, 1.5], [np.nan] * 6], seeds=[1, 1])
    c = pickle.loads(pickle.dumps(b))
    for a in ("status", "ok", "seeds", "iterations", "total_s", "times"):
        assert np.array_equal(getattr(c, a), getattr(b, a)), a
    assert c.message == b.message
    assert np.array_equal(c.controls, b.controls, equal_nan=True)
    assert np.array_equal(c.states, b.states, equal_nan=True)


def _plan_in_child(scenario):
    return hp.plan(scenario, seed=1)


def test_multiprocessing_plans_in_a_child(simple):
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        p = pool.apply(_plan_in_child, (simple,))
    assert np.array_equal(p.controls, hp.plan(simple, seed=1).controls)
