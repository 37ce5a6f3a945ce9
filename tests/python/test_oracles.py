# SPDX-License-Identifier: MIT
"""mocapkit against the independent oracles in shared/oracles, with the C++ tests' tolerances.

BVH: Blender 3.4's importer (tolerance max(1e-4, 2e-6 x the largest coordinate), as
bvh_conformance_test.cpp). ASF/AMC: AMCParser in float64 (1e-6 units, asf_oracle_test.cpp).
glTF: three.js node world positions and skinned vertices at the oracle times that lie on a 1 ms
grid (1e-4; SimpleSkin 1e-3 for its non-unit rotation keys, gltf_oracle_test.cpp).
"""

import warnings

import numpy as np
import pytest

import mocapkit
from conftest import load_json, shared_files, shared_oracles


def _params(items):
    return items or [pytest.param(None, marks=pytest.mark.skip(reason="no shared fixtures"))]


@pytest.mark.parametrize("rel", _params(shared_files("bvh", ".bvh")))
def test_bvh_fk_matches_blender(shared, rel):
    oracle = load_json(shared / "oracles" / (rel + ".json"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mocapkit.MocapWarning)  # frame-count notes of some files
        motion = mocapkit.read(shared / "data" / rel)
    assert motion.joint_names == oracle["joints"]
    names = motion.joint_names
    parents = [None if p < 0 else names[p] for p in motion.parents]
    assert parents == oracle["parents"]
    assert [names[e[0]] for e in motion.end_sites] == [s["parent"] for s in oracle["end_sites"]]
    frames = oracle["frames"]
    points = motion.fk(frames, end_sites=True)
    expected = np.concatenate([np.asarray(oracle["positions"], dtype=float).reshape(len(frames), -1, 3)] +
                              [np.asarray(s["positions"], dtype=float)[:, None, :] for s in oracle["end_sites"]], axis=1)
    assert points.shape == expected.shape
    tolerance = max(1e-4, 2e-6 * np.abs(expected).max())
    error = np.linalg.norm(points - expected, axis=2).max()
    assert error <= tolerance, f"{rel}: max error {error:.3g} over tolerance {tolerance:.3g}"


def _asf_oracles():
    return [r for r in shared_oracles("asf_amc")]


@pytest.mark.parametrize("rel", _params(_asf_oracles()))
def test_asf_amc_fk_matches_amcparser(shared, rel):
    oracle = load_json(shared / "oracles" / rel)
    motion = mocapkit.read(shared / "data" / oracle["data"], skeleton=shared / "data" / oracle["asf"])
    assert motion.frame_count == oracle["frame_count"]
    assert motion.joint_names == oracle["joints"]
    names = motion.joint_names
    parents = motion.parents
    # A bone's position in the oracle is its END point: its first child's origin, or its end site.
    first_child = {}
    for j in range(1, len(names)):
        first_child.setdefault(int(parents[j]), j)
    sites = {e[2]: k for k, e in enumerate(motion.end_sites)}
    points = motion.fk(oracle["frames"], end_sites=True)
    J = len(names)
    worst = 0.0
    for k in range(len(oracle["frames"])):
        for j, name in enumerate(oracle["joints"]):
            if j == 0:
                ours = points[k, 0]
            elif j in first_child:
                ours = points[k, first_child[j]]
            else:
                ours = points[k, J + sites[name]]
            worst = max(worst, float(np.linalg.norm(ours - np.asarray(oracle["positions"][k][j]))))
    assert worst <= 1e-6, f"{rel}: max error {worst:.3g}"


def _gltf_oracles():
    return [r for r in shared_oracles("gltf") if r.endswith(".json")]


def _gltf_case(shared, rel):
    oracle = load_json(shared / "oracles" / rel)
    options = {"sample_rate": 1000}
    if oracle["animation"] is not None:
        options["animation"] = oracle["animation_index"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mocapkit.MocapWarning)  # unnamed nodes renamed, joints in no scene
        motion = mocapkit.read(shared / "data" / oracle["data"], **options)
    tolerance = 1e-3 if "SimpleSkin" in oracle["data"] else 1e-4
    # The oracle times that are frames of the 1 ms clip.
    on_grid = []
    for t, time in enumerate(oracle["times"]):
        frame = (time - motion.start_time) * 1000.0
        if abs(frame - round(frame)) <= 1e-6 and 0 <= round(frame) < motion.frame_count:
            on_grid.append((t, int(round(frame))))
    return oracle, motion, tolerance, on_grid


@pytest.mark.parametrize("rel", _params(_gltf_oracles()))
def test_gltf_fk_matches_threejs(shared, rel):
    oracle, motion, tolerance, on_grid = _gltf_case(shared, rel)
    nodes = motion.source_nodes
    assert nodes is not None and len(nodes) == motion.joint_count
    assert on_grid, "no oracle time on the sample grid"
    points = motion.fk([f for _, f in on_grid])
    expected = np.asarray([[oracle["world_positions"][t][n] for n in nodes] for t, _ in on_grid], dtype=float)
    error = np.linalg.norm(points - expected, axis=2).max()
    assert error <= tolerance, f"{rel}: max error {error:.3g}"


def _skinned_gltf_oracles():
    from conftest import shared_dir
    return [r for r in _gltf_oracles() if load_json(shared_dir() / "oracles" / r).get("skinned")]


@pytest.mark.parametrize("rel", _params(_skinned_gltf_oracles()))
def test_gltf_skinned_vertices_match_threejs(shared, rel):
    oracle, motion, tolerance, on_grid = _gltf_case(shared, rel)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mocapkit.MocapWarning)
        mesh = mocapkit.read_mesh(shared / "data" / oracle["data"])
    # The mesh's vertices are its skinned primitives one after another, in node/primitive order.
    entries = sorted(oracle["skinned"], key=lambda e: (e["node"], e["primitive"]))
    offsets = np.cumsum([0] + [e["vertex_count"] for e in entries])
    assert mesh.mesh_count == len(entries) and mesh.vertex_count == offsets[-1]
    times = [motion.start_time + f / 1000.0 for _, f in on_grid]
    frames = mocapkit.skin(motion, mesh, times=times)
    assert frames.shape == (len(times), mesh.vertex_count, 3) and frames.dtype == np.float32
    worst = 0.0
    for entry, offset in zip(entries, offsets):
        expected = np.asarray([entry["positions"][t] for t, _ in on_grid], dtype=float)
        ours = frames[:, offset + np.asarray(entry["vertices"], dtype=int), :].astype(float)
        worst = max(worst, float(np.linalg.norm(ours - expected, axis=2).max()))
    assert worst <= tolerance, f"{rel}: max error {worst:.3g}"


@pytest.mark.parametrize("rel", _params(shared_files("bvh", ".bvh")))
def test_bvh_round_trip_is_value_exact(shared, rel, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mocapkit.MocapWarning)
        a = mocapkit.read(shared / "data" / rel)
        mocapkit.write(a, tmp_path / "out.bvh")
        b = mocapkit.read(tmp_path / "out.bvh")
    _assert_same_motion(a, b)


@pytest.mark.parametrize("rel", _params(_asf_oracles()))
def test_asf_amc_round_trip_is_value_exact(shared, rel, tmp_path):
    oracle = load_json(shared / "oracles" / rel)
    a = mocapkit.read(shared / "data" / oracle["data"], skeleton=shared / "data" / oracle["asf"])
    mocapkit.write(a, tmp_path / "out.amc")
    assert (tmp_path / "out.asf").exists()
    b = mocapkit.read(tmp_path / "out.amc", skeleton=tmp_path / "out.asf", fps=a.rate)
    _assert_same_motion(a, b)


def _assert_same_motion(a, b):
    """Same skeleton, timing and poses: rotations equal up to sign within 1e-12, every world
    position within 1e-9 of the motion's extent (the C++ round-trip tests' kExactRel)."""
    assert b.joint_names == a.joint_names
    assert np.array_equal(b.parents, a.parents)
    assert b.frame_count == a.frame_count and b.rate == a.rate
    np.testing.assert_allclose(b.rest_offsets, a.rest_offsets, rtol=0, atol=1e-12 * max(1.0, np.abs(a.rest_offsets).max()))
    qa, qb = a.local_rotations, b.local_rotations
    dot = np.abs(np.sum(qa * qb, axis=2))
    assert (1.0 - dot).max() <= 1e-12, f"rotations differ: 1 - |q.q'| up to {(1.0 - dot).max():.3g}"
    pa, pb = a.fk(end_sites=True), b.fk(end_sites=True)
    extent = max(1.0, np.abs(pa).max())
    assert np.abs(pa - pb).max() <= 1e-9 * extent
