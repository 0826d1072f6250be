"""One plan from Python is `hoverplan plan`'s plan, bit for bit; its arrays, plan.json, the
trajectory sample and the verification."""

import csv
import json

import numpy as np
import pytest

import hoverplan as hp


def test_same_controls_as_the_cli(cli, simple, tmp_path):
    out = tmp_path / "cli.json"
    cli("plan", "simple", "--seed", 3, "--out", out, "-q")
    doc = json.loads(out.read_text())  # Python's json is correctly rounded: exact
    p = hp.plan(simple, seed=3)
    assert p.status == doc["status"] == "success" and p.ok and p.message is None and p.seed == 3
    assert np.array_equal(p.controls, np.array(doc["controls"]))
    assert np.array_equal(p.states, np.array(doc["states"]))
    assert np.array_equal(p.times, np.array(doc["times"]))
    assert np.array_equal(p.refined_path, np.array(doc["refined_path"]))
    assert p.solver["iterations"] == doc["solver"]["iterations"]


def test_arrays_have_the_documented_shapes_and_are_read_only(simple):
    p = hp.plan(simple, seed=1, threads=1)
    n = simple.horizon_steps
    assert p.times.shape == (n + 1,) and p.states.shape == (n + 1, 10) and p.controls.shape == (n, 3)
    assert p.prepath.shape[1] == 3 and p.refined_path.shape[1] == 3
    assert p.controls.dtype == np.float64
    with pytest.raises(ValueError):
        p.controls[0, 0] = 1.0
    assert set(p.timings) >= {"load", "roadmap", "nlp", "verify", "total"}
    assert p.solver["name"] == "sqp" and p.verification["safe"]


def test_threads_do_not_change_the_plan(simple):
    assert np.array_equal(hp.plan(simple, seed=2, threads=1).controls, hp.plan(simple, seed=2, threads=2).controls)


def test_sample_is_what_csv_writes(cli, simple, tmp_path):
    out = tmp_path / "traj.csv"
    cli("plan", "simple", "--seed", 3, "--csv", out, "-q")
    with open(out) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    s = hp.plan(simple, seed=3).sample(dt=0.01)
    assert list(s) == header
    assert np.array_equal(np.round(s["t"], 3), data[:, 0])
    for k, name in enumerate(header[1:], start=1):
        assert np.array_equal(s[name], data[:, k]), name
    coarse = hp.plan(simple, seed=3).sample(dt=0.1)
    assert len(coarse["t"]) == (len(s["t"]) - 1) // 10 + 1


def test_json_round_trip_and_verify(cli, simple, tmp_path):
    p = hp.plan(simple, seed=1)
    path = tmp_path / "plan.json"
    p.save(path)
    doc = json.loads(path.read_text())
    assert doc["format"] == "hoverplan.plan/1" and json.loads(p.to_json()) == doc
    q = hp.load_plan(path)
    for a in ("times", "states", "controls", "prepath", "refined_path"):
        assert np.array_equal(getattr(q, a), getattr(p, a)), a
    assert (q.status, q.seed, q.timings) == (p.status, p.seed, p.timings)
    r = hp.verify(q, simple)
    assert r.safe and r.min_clearance >= simple.d_min and r.d_min == simple.d_min
    # The CLI reads the file Python wrote, and finds the same.
    v = cli("verify", path, "--scenario", "simple")
    assert v.returncode == 0 and f"min {r.min_clearance:.3f} m" in v.stdout + v.stderr


def test_a_failed_plan_is_a_status(simple):
    p = hp.plan(simple, seed=1, time_limit=0.0)
    assert p.status == "timeout" and not p.ok and p.message
    assert p.controls.shape == (0, 3)
    assert all(len(v) == 0 for v in p.sample().values())


def test_start_and_goal_override(simple):
    p = hp.plan(simple, seed=1, goal=(4.0, 2.0, 1.5))
    assert p.ok and p.goal == [4.0, 2.0, 1.5]
    assert np.allclose(p.states[-1][:3], [4.0, 2.0, 1.5], atol=0.05)


def test_a_saved_plan_names_its_mesh_wherever_it_is_written(cli, tmp_path, monkeypatch):
    # A scenario file loaded by a path relative to the working directory, its plan saved into
    # another directory: the CLI's view and verify (with --scenario) still find the mesh.
    cli("scenario", "export", "simple", tmp_path / "worlds")
    monkeypatch.chdir(tmp_path)
    sc = hp.Scenario.load("worlds/simple.toml")
    p = hp.plan(sc, seed=1)
    (tmp_path / "out").mkdir()
    p.save(tmp_path / "out" / "plan.json")
    r = cli("view", tmp_path / "out" / "plan.json", "--out", tmp_path / "out" / "view.html", check=False)
    assert r.returncode == 0, r.stderr
    r = cli("verify", tmp_path / "out" / "plan.json", "--scenario", tmp_path / "worlds" / "simple.toml", check=False)
    assert r.returncode == 0, r.stderr
