# SPDX-License-Identifier: MIT
"""Fixtures of the mocapkit tests: the shared data and oracles, the CLI, scratch folders.

ctest runs these with PYTHONPATH at the build's python/ folder (the package as built),
MOCAP_CLI at the mocap binary and MOCAP_SHARED_DIR at ../shared unless set.
"""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def shared_dir():
    return pathlib.Path(os.environ.get("MOCAP_SHARED_DIR") or os.environ.get("MOCAP_SHARED_DIR_DEFAULT")
                        or REPO.parent / "shared")


def shared_files(folder, suffix):
    """Files below shared/data/FOLDER ending in SUFFIX, relative to shared/data (empty when absent)."""
    root = shared_dir() / "data"
    if not (root / folder).is_dir():
        return []
    return sorted(str(p.relative_to(root)) for p in (root / folder).rglob("*") if p.name.lower().endswith(suffix))


def shared_oracles(folder):
    root = shared_dir() / "oracles"
    if not (root / folder).is_dir():
        return []
    return sorted(str(p.relative_to(root)) for p in (root / folder).rglob("*.json"))


@pytest.fixture(scope="session")
def shared():
    d = shared_dir()
    if not (d / "data").is_dir():
        pytest.skip(f"needs the shared fixtures at {d} (set MOCAP_SHARED_DIR)")
    return d


def load_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("MOCAP_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("MOCAP_CLI does not name the mocap binary")

    def run(*args):
        return subprocess.run([path, *map(str, args)], capture_output=True, text=True)

    return run


@pytest.fixture(scope="session")
def demo_walk(tmp_path_factory, cli):
    """The bundled procedural walk (mocap demo): 21 joints, 61 frames at 30 fps, centimetres."""
    path = tmp_path_factory.mktemp("demo") / "walk.bvh"
    assert cli("demo", path).returncode == 0
    return path
