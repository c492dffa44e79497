"""Shared fixtures: the build and source trees (from ctest's environment, else the checkout's
build/), the project's data and tools, and helpers to run the tools."""

import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest

SOURCE = pathlib.Path(os.environ.get("PBVO_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
BUILD = pathlib.Path(os.environ.get("PBVO_BUILD_DIR", SOURCE / "build"))
BUNNY = SOURCE / "data" / "stanford-bunny" / "bun_zipper.ply"


def tool(name):
    return str(BUILD / "tools" / name / name)


@pytest.fixture
def bunny_path():
    return str(BUNNY)


def write_queries(path, q):
    """Q as pbvo-probe's CSV, every coordinate with Python's shortest round-trip repr."""
    with open(path, "w") as f:
        f.write("x,y,z\n")
        for x, y, z in q:
            f.write(f"{float(x)!r},{float(y)!r},{float(z)!r}\n")


def probe(tmp_path, q, *args):
    """pbvo-probe on the queries q: its output CSV as a float64 array (columns after x, y, z)."""
    qf, out = tmp_path / "q.csv", tmp_path / "out.csv"
    write_queries(qf, q)
    subprocess.run([tool("pbvo-probe"), "--queries", str(qf), "--out", str(out), "--quiet",
                    *args], check=True)
    with open(out) as f:
        rows = list(csv.reader(f))
    return np.array([[float(v) for v in r[3:]] for r in rows[1:]])
