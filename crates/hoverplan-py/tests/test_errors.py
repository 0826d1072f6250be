"""Every exception class, with the CLI's message for the same input."""

import threading
import time

import pytest

import hoverplan as hp


def test_the_hierarchy():
    for cls in (hp.ScenarioError, hp.MeshError, hp.QueryError, hp.PlanFileError):
        assert issubclass(cls, hp.HoverplanError) and issubclass(cls, ValueError)
    assert issubclass(hp.HoverplanError, ValueError)


def test_scenario_error_is_the_clis(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('mesh = "m.obj"\nbounds_min = [0, 0, 0]\nbounds_max = [1, 1, 1]\nstart = [0.5, 0.5, 0.5]\n'
                   'goal = [0.5, 0.5, 0.5]\nd_min = -1\nprm_nodes = 10\nhorizon_steps = 10\nfinal_time = 10\n')
    with pytest.raises(hp.ScenarioError) as e:
        hp.Scenario.load(bad)
    assert "d_min = -1: must be a positive number of metres" in str(e.value)
    r = cli("plan", bad, check=False)
    assert r.returncode == 2 and str(e.value) in r.stderr


def test_mesh_error_from_a_file(tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
    s = tmp_path / "s.toml"
    s.write_text('mesh = "m.obj"\nbounds_min = [0, 0, 0]\nbounds_max = [1, 1, 1]\nstart = [0.5, 0.5, 0.5]\n'
                 'goal = [0.5, 0.5, 0.5]\nd_min = 0.1\nprm_nodes = 10\nhorizon_steps = 10\nfinal_time = 10\n')
    with pytest.raises(hp.MeshError):
        hp.Scenario.load(s)


def test_os_errors():
    with pytest.raises(FileNotFoundError) as e:
        hp.Scenario.load("no/such/world.toml")
    assert "cannot read scenario file" in str(e.value)
    with pytest.raises(FileNotFoundError):
        hp.load_plan("no/such/plan.json")


def test_query_error_for_a_start_in_the_wall(simple):
    with pytest.raises(hp.QueryError) as e:
        hp.plan(simple, start=(8.0, 2.0, 1.5))
    assert "start = (8, 2, 1.5)" in str(e.value) and "closer than d_min" in str(e.value)


def test_plan_file_error(simple, tmp_path):
    f = tmp_path / "p.json"
    f.write_text('{"format": "other"}')
    with pytest.raises(hp.PlanFileError):
        hp.load_plan(f)
    p = hp.plan(simple, seed=1)
    f.write_text(p.to_json().replace("hoverplan.plan/1", "hoverplan.plan/9"))
    with pytest.raises(hp.PlanFileError) as e:
        hp.load_plan(f)
    assert '"hoverplan.plan/9" is not "hoverplan.plan/1"' in str(e.value)
    # A plan without controls cannot be verified; a plan for another scenario is refused.
    with pytest.raises(hp.PlanFileError, match="no plan to verify"):
        hp.verify(hp.plan(simple, seed=1, time_limit=0.0), simple)
    with pytest.raises(hp.PlanFileError, match="plan file inconsistent"):
        hp.verify(p, hp.Scenario.load("maze"))


def test_bad_options_raise_hoverplan_error(simple):
    with pytest.raises(hp.HoverplanError, match="threads must be at least 1"):
        hp.plan(simple, threads=0)
    with pytest.raises(hp.HoverplanError, match="non-negative number of seconds"):
        hp.plan(simple, time_limit=-1.0)
    with pytest.raises(hp.HoverplanError, match="dt = 0"):
        hp.plan(simple, seed=1).sample(dt=0)


def test_planning_releases_the_gil(simple):
    """A Python thread keeps running while another plans."""
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        before = len(ticks)
        hp.plan_batch(simple, [[2, 2, 1.5, 14, 2, 1.5]] * 4, seeds=[1, 2, 3, 4], threads=1)
        during = len(ticks) - before
    finally:
        stop.set()
        t.join()
    assert during > 10
