"""Shared fixtures. The tests run against the installed package (not the source tree); the
ones that compare with the CLI need its binary: ``$HOVERPLAN_CLI`` (scripts/test sets it to
the one `cargo test` built), else ``hoverplan`` on the PATH."""

import os
import shutil
import subprocess

import pytest

import hoverplan as hp


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("HOVERPLAN_CLI") or shutil.which("hoverplan")
    if not path:
        pytest.skip("no hoverplan binary: set HOVERPLAN_CLI (scripts/test does)")
    assert os.path.exists(path), f"HOVERPLAN_CLI={path} does not exist"

    def run(*args, check=True):
        r = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        if check and r.returncode not in (0, 1):
            raise AssertionError(f"hoverplan {' '.join(map(str, args))}: exit {r.returncode}: {r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def simple():
    return hp.Scenario.load("simple")


def read_obj(path):
    """The vertices and faces of an OBJ written by `hoverplan scenario export` (v and f lines)."""
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if parts and parts[0] == "v":
                vertices.append([float(x) for x in parts[1:4]])
            elif parts and parts[0] == "f":
                faces.append([int(x.split("/")[0]) - 1 for x in parts[1:4]])
    return vertices, faces
