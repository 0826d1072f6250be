"""Scenario.from_mesh: a mesh given as arrays gives the same plan as the same mesh in a file."""

import sys

import numpy as np
import pytest

import hoverplan as hp

from conftest import read_obj

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    tomllib = pytest.importorskip("tomli")


def test_from_mesh_of_the_exported_maze_plans_as_the_file(cli, tmp_path):
    cli("scenario", "export", "maze", tmp_path)
    toml = tmp_path / "maze.toml"
    settings = tomllib.loads(toml.read_text())
    vertices, faces = read_obj(tmp_path / settings["mesh"])
    sc = hp.Scenario.from_mesh(
        np.array(vertices),
        np.array(faces),
        bounds_min=settings["bounds_min"],
        bounds_max=settings["bounds_max"],
        start=settings["start"],
        goal=settings["goal"],
        d_min=settings["d_min"],
        horizon_steps=settings["horizon_steps"],
        final_time=settings["final_time"],
        settings=settings,
    )
    from_file = hp.Scenario.load(toml)
    assert sc.settings == {**from_file.settings, "mesh": "from_mesh"}
    a, b = hp.plan(sc, seed=1), hp.plan(from_file, seed=1)
    assert a.status == b.status
    assert np.array_equal(a.controls, b.controls) and np.array_equal(a.states, b.states)


def test_from_mesh_defaults_take_the_box_from_the_mesh(simple):
    v, f = simple.mesh()
    assert v.shape[1] == 3 and f.shape[1] == 3 and f.dtype == np.int64
    sc = hp.Scenario.from_mesh(v.tolist(), f.tolist(), start=simple.start, goal=simple.goal)
    assert sc.bounds_min == list(v.min(axis=0)) and sc.bounds_max == list(v.max(axis=0))
    assert sc.mesh_source == "from_mesh" and sc.d_min == 0.5


@pytest.mark.parametrize(
    "vertices, faces, words",
    [
        ([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], [[0, 1, 2]], "vertex 2 has a non-finite coordinate"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]], "triangle 0 uses vertex index 3, but the mesh has 3 vertices"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, -1]], "triangle 0 uses vertex index -1"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1.5, 2]], "must be integers"),
        ([[0, 0], [1, 0]], [[0, 1, 2]], "vertices must have shape (V, 3)"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [0, 1, 2], "faces must have shape (F, 3)"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.zeros((0, 3), dtype=int), "the mesh has no triangles"),
    ],
)
def test_bad_meshes_raise_mesh_error_naming_the_value(vertices, faces, words):
    with pytest.raises(hp.MeshError, match=None) as e:
        hp.Scenario.from_mesh(vertices, faces, start=(0, 0, 5), goal=(1, 1, 5))
    assert words in str(e.value) and isinstance(e.value, ValueError)
