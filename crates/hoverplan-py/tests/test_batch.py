"""plan_batch: each row's plan is `hoverplan plan --queries`'s; a bad row is "invalid"."""

import json

import numpy as np
import pytest

import hoverplan as hp

# Quick SIMPLE hops (start, goal) and their seeds.
QUERIES = np.array(
    [
        [2, 2, 1.5, 4, 2, 1.5],
        [2, 2, 1.5, 3, 3, 1.5],
        [3, 2, 1.5, 2, 3, 1.5],
        [2, 2, 1.5, 14, 2, 1.5],
    ],
    dtype=float,
)
SEEDS = np.array([1, 2, 1, 1])


def test_batch_rows_are_the_clis(cli, simple, tmp_path):
    q = tmp_path / "q.csv"
    q.write_text("sx,sy,sz,gx,gy,gz,seed\n" + "".join(",".join(map(str, [*r, s])) + "\n" for r, s in zip(QUERIES, SEEDS)))
    out = tmp_path / "plans.jsonl"
    cli("plan", "simple", "--queries", q, "--out", out, "-q")
    docs = [json.loads(line) for line in out.read_text().splitlines()]
    b = hp.plan_batch(simple, QUERIES, seeds=SEEDS)
    n = simple.horizon_steps
    assert len(b) == 4 and b.controls.shape == (4, n, 3) and b.states.shape == (4, n + 1, 10)
    assert b.status.shape == (4,) and b.times.shape == (n + 1,)
    assert list(b.status) == [d["status"] for d in docs]
    assert list(b.seeds) == list(SEEDS)
    for i, d in enumerate(docs):
        assert np.array_equal(b.controls[i], np.array(d["controls"])), i
        assert np.array_equal(b.states[i], np.array(d["states"])), i
        assert b.iterations[i] == d["solver"]["iterations"]
    # The order and the thread count change nothing.
    rev = hp.plan_batch(simple, QUERIES[::-1], seeds=SEEDS[::-1], threads=1)
    assert np.array_equal(rev.controls[::-1], b.controls, equal_nan=True)


def test_bad_rows_are_invalid_never_an_exception(simple):
    q = np.array([[2, 2, 1.5, 4, 2, 1.5], [np.nan, 2, 1.5, 4, 2, 1.5], [8, 2, 1.5, 4, 2, 1.5], [2, 2, 1.5, 99, 2, 1.5],
                  [2, 2, 1.5, 4, 2, 1.5]])
    b = hp.plan_batch(simple, q, seeds=[1, 1, 1, 1, -3])
    assert list(b.status) == ["success", "invalid", "invalid", "invalid", "invalid"]
    assert list(b.ok) == [True, False, False, False, False]
    assert "finite" in b.message[1] and "d_min" in b.message[2] and "outside the sampling box" in b.message[3]
    assert "seed = -3" in b.message[4]
    assert b.message[0] is None
    assert np.isnan(b.controls[1:]).all() and not np.isnan(b.controls[0]).any()


def test_one_seed_for_all_and_the_scenarios_by_default(simple):
    b = hp.plan_batch(simple, QUERIES[:2], seeds=7)
    assert list(b.seeds) == [7, 7]
    assert list(hp.plan_batch(simple, QUERIES[:1]).seeds) == [simple.seed]


@pytest.mark.parametrize(
    "queries, seeds, words",
    [
        (np.zeros((3, 5)), None, "queries must have shape (n, 6)"),
        (np.zeros(6), None, "queries must have shape (n, 6)"),
        (np.zeros((2, 6)), [1, 2, 3], "seeds must have shape (2,)"),
        (np.zeros((2, 6)), [1.5, 2], "seeds: must be integers"),
        ([["a"] * 6], None, "queries: not an array of numbers"),
    ],
)
def test_bad_arrays_raise_query_error(simple, queries, seeds, words):
    with pytest.raises(hp.QueryError) as e:
        hp.plan_batch(simple, queries, seeds=seeds)
    assert words in str(e.value)
