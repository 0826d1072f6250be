"""hoverplan.ray on a local 2-CPU cluster: 200 queries over two worlds give exactly
plan_batch's results."""

import numpy as np
import pytest

import hoverplan as hp

ray = pytest.importorskip("ray", reason="the ray extra: pip install hoverplan[ray]")
hr = pytest.importorskip("hoverplan.ray")

N_QUERIES = 200


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    ray.data.DataContext.get_current().enable_progress_bars = False
    yield
    ray.shutdown()


def quick_queries(n, seed):
    """Short hops in SIMPLE's free space west of its wall (quick to plan), from a seeded RNG."""
    rng = np.random.default_rng(seed)
    start = np.column_stack([rng.uniform(2, 3, n), rng.uniform(2, 3, n), np.full(n, 1.5)])
    goal = start + np.column_stack([rng.uniform(0.5, 1.5, n), rng.uniform(-0.5, 0.5, n), np.zeros(n)])
    return np.hstack([start, goal])


def test_plan_dataset_over_two_worlds_equals_plan_batch(cluster, simple):
    # The second world: SIMPLE's mesh given as arrays, with another d_min (it pickles to the
    # actors with its mesh).
    v, f = simple.mesh()
    other = hp.Scenario.from_mesh(v, f, start=simple.start, goal=simple.goal, d_min=0.4, settings=simple.settings)
    worlds = ["simple", other]
    q = quick_queries(N_QUERIES, seed=0)
    world = np.arange(N_QUERIES) % 2
    seeds = np.arange(N_QUERIES) % 3
    table = {"qid": np.arange(N_QUERIES), "world": world, "seed": seeds,
             **{c: q[:, k] for k, c in enumerate(hr.QUERY_COLUMNS)}}
    ds = hr.plan_dataset(worlds, table, batch_size=25)
    got = ds.to_pandas().sort_values("qid").reset_index(drop=True)
    assert len(got) == N_QUERIES
    assert set(got.columns) >= {"sx", "sy", "sz", "gx", "gy", "gz", "seed", "world", "qid", *hr.RESULT_COLUMNS}
    for w, scenario in enumerate([simple, other]):
        rows = np.nonzero(world == w)[0]
        b = hp.plan_batch(scenario, q[rows], seeds=seeds[rows])
        part = got.iloc[rows]
        assert list(part["status"]) == list(b.status)
        assert list(part["iterations"]) == list(b.iterations)
        assert np.array_equal(np.stack(part["controls"].to_numpy()), b.controls, equal_nan=True)
        assert np.array_equal(np.stack(part["states"].to_numpy()), b.states, equal_nan=True)
    assert (got["status"] == "success").mean() > 0.9


def test_planner_is_a_map_batches_callable(cluster, tmp_path):
    q = quick_queries(8, seed=1)
    df = {c: q[:, k] for k, c in enumerate(hr.QUERY_COLUMNS)}
    ds = ray.data.from_items([{k: float(v[i]) for k, v in df.items()} | {"seed": 1} for i in range(8)])
    out = ds.map_batches(hr.Planner, fn_constructor_args=("simple",), batch_size=4, concurrency=1)
    rows = out.to_pandas()
    b = hp.plan_batch(hp.Scenario.load("simple"), rows[list(hr.QUERY_COLUMNS)].to_numpy(), seeds=rows["seed"].to_numpy())
    assert list(rows["status"]) == list(b.status)
    assert np.array_equal(np.stack(rows["controls"].to_numpy()), b.controls, equal_nan=True)
    out.write_parquet(str(tmp_path / "plans"))
    assert any((tmp_path / "plans").iterdir())


def test_planner_without_ray_on_a_dataframe():
    pd = pytest.importorskip("pandas")
    q = quick_queries(3, seed=2)
    df = pd.DataFrame({c: q[:, k] for k, c in enumerate(hr.QUERY_COLUMNS)})
    out = hr.Planner("simple")(df)
    assert list(out) == [*hr.QUERY_COLUMNS, *hr.RESULT_COLUMNS] and out["controls"].shape[0] == 3
    with pytest.raises(hp.QueryError, match="no column 'gz'"):
        hr.Planner("simple")(df.drop(columns="gz"))
