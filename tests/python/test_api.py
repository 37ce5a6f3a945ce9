# SPDX-License-Identifier: MIT
"""The mocapkit API: views, shapes, errors and warnings as the CLI gives them, the GIL, caches."""

import fractions
import re
import threading
import time
import warnings

import numpy as np
import pytest

import mocapkit


@pytest.fixture()
def walk(demo_walk):
    return mocapkit.read(demo_walk)


# ---- Motion and its views ---------------------------------------------------------------

def test_motion_fields(walk):
    assert walk.joint_count == 21 and len(walk.joint_names) == 21
    assert walk.frame_count == 61
    assert walk.rate == fractions.Fraction(30) and isinstance(walk.rate, fractions.Fraction)
    assert walk.parents.dtype == np.int32 and walk.parents[0] == -1
    assert all(walk.parents[j] < j for j in range(walk.joint_count))
    assert walk.rest_offsets.shape == (21, 3)
    assert walk.local_rotations.shape == (61, 21, 4) and walk.local_rotations.dtype == np.float64
    np.testing.assert_allclose(np.linalg.norm(walk.local_rotations, axis=2), 1.0, atol=1e-12)
    assert walk.root_translations.shape == (61, 3)
    assert walk.coordinates["up"] == "+y"
    assert walk.source_format == "bvh"


def test_rotations_and_translations_are_views_not_copies(walk):
    first, second = walk.local_rotations, walk.local_rotations
    assert not first.flags.owndata and np.shares_memory(first, second)
    assert first.flags.writeable
    assert np.shares_memory(walk.root_translations, walk.local_translations)
    before = walk.fk(10)
    # Writing through the view changes the motion: turn the root 90 degrees about y at frame 10.
    first[10, 0] = [0.0, np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4)]
    after = walk.fk(10)
    assert not np.allclose(before[0, 1:], after[0, 1:])
    np.testing.assert_array_equal(before[0, 0], after[0, 0])  # the root's own origin does not turn
    walk.root_translations[:, 1] += 5.0
    np.testing.assert_allclose(walk.fk(10)[0, 0], after[0, 0] + [0, 5, 0], atol=1e-12)


def test_a_view_keeps_its_motion_alive(demo_walk):
    rotations = mocapkit.read(demo_walk).local_rotations  # the Motion object is gone here
    import gc
    gc.collect()
    np.testing.assert_allclose(np.linalg.norm(rotations, axis=2), 1.0, atol=1e-12)


def test_wrong_shapes_and_dtypes_are_value_errors_naming_the_shape(walk):
    with pytest.raises(ValueError, match=re.escape("(F, J, 4) = (61, 21, 4), got (61, 21, 3)")):
        walk.local_rotations = np.zeros((61, 21, 3))
    with pytest.raises(ValueError, match=re.escape("(F, 3) = (61, 3)")):
        walk.root_translations = np.zeros((60, 3))
    with pytest.raises(ValueError, match="dtype"):
        walk.local_rotations = np.full((61, 21, 4), "x")
    with pytest.raises(ValueError, match=re.escape("(F, V, 3)")):
        mocapkit.write_cache("never.pc2", np.zeros((4, 10)))
    with pytest.raises(ValueError, match="dtype"):
        mocapkit.write_cache("never.pc2", np.zeros((4, 10, 3), dtype=object))
    with pytest.raises(IndexError):
        walk.fk([61])


def test_assigning_arrays_copies_into_the_motion(walk):
    q = walk.local_rotations.copy()
    q[:, 1] = [0.0, 0.0, 0.0, 1.0]
    walk.local_rotations = q
    np.testing.assert_array_equal(walk.local_rotations[:, 1], np.tile([0.0, 0.0, 0.0, 1.0], (61, 1)))


def test_fk_positions_matrices_and_end_sites(walk):
    positions = walk.fk()
    assert positions.shape == (61, 21, 3)
    matrices = walk.fk(slice(0, 61, 10), matrices=True)
    assert matrices.shape == (7, 21, 4, 4)
    np.testing.assert_allclose(matrices[:, :, :3, 3], positions[::10], atol=1e-12)
    np.testing.assert_allclose(matrices[:, :, 3], np.tile([0, 0, 0, 1.0], (7, 21, 1)), atol=0)
    with_sites = walk.fk([0, -1], end_sites=True)
    assert with_sites.shape == (2, 21 + len(walk.end_sites), 3)
    np.testing.assert_array_equal(with_sites[1, :21], positions[60])


def test_fk_agrees_with_the_cli(walk, demo_walk, cli):
    import json
    run = cli("fk", demo_walk, "--frames", "0,30,60")
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert data["joints"] == walk.joint_names
    np.testing.assert_allclose(walk.fk(data["frames"]), np.asarray(data["positions"]), rtol=0, atol=1e-12)


# ---- errors and warnings as the CLI gives them -------------------------------------------

HOSTILE = {
    "bad_number.bvh": "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 x\n}\n",
    "bad_row.bvh": ("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n"
                    "  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n0 0 1e999\n"),
    "bad.gltf": '{"asset": {"version": "2.0"}, "nodes": [{"children": [5]}], "scenes": [{"nodes": [0]}]}',
    "truncated.glb": "glTF\x02\x00\x00\x00",
    "bad.amc": ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 zz\n",
}


def _cli_error(cli, path, *extra):
    run = cli("info", path, *extra)
    lines = [l for l in run.stderr.splitlines() if ": error" in l]
    return run.returncode, lines[0] if lines else run.stderr.strip()


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_a_bad_file_raises_the_cli_code_and_location(tmp_path, cli, name, shared):
    path = tmp_path / name
    path.write_bytes(HOSTILE[name].encode("latin-1"))
    extra = []
    options = {}
    if name.endswith(".amc"):
        asf = shared / "data" / "asf_amc" / "cmu" / "01.asf"
        extra, options = ["--skeleton", asf], {"skeleton": asf}
    code, line = _cli_error(cli, path, *extra)
    assert code == 3, line
    with pytest.raises(mocapkit.InputError) as caught:
        mocapkit.read(path, **options)
    e = caught.value
    assert e.exit_code == code
    assert str(e) == line
    assert line.startswith(f"{path}")
    assert f"error[{e.code}]" in line
    if e.line is not None:
        assert f"{path}:{e.line}:{e.column}:" in line
    assert e.diagnostics and e.diagnostics[0]["code"] == e.code


def test_a_missing_file_is_a_file_error(tmp_path, cli):
    path = tmp_path / "missing.bvh"
    code, line = _cli_error(cli, path)
    with pytest.raises(mocapkit.FileError) as caught:
        mocapkit.read(path)
    assert code == caught.value.exit_code == 4
    assert str(caught.value) == line and caught.value.code == "GEN001"
    assert isinstance(caught.value, OSError)


def test_a_bad_option_is_a_usage_error(demo_walk, cli):
    assert cli("info", demo_walk, "--units", "furlongs").returncode == 2
    with pytest.raises(mocapkit.UsageError) as caught:
        mocapkit.read(demo_walk, units="furlongs")
    assert caught.value.exit_code == 2 and "furlongs" in str(caught.value)
    assert isinstance(caught.value, ValueError)


def test_warnings_carry_code_and_location_and_strict_makes_them_errors(tmp_path, cli):
    path = tmp_path / "frames.bvh"
    path.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n"
                    "  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n0 0 0\n0 0 0\n")
    run = cli("info", path)
    cli_warning = [l for l in run.stderr.splitlines() if "warning[" in l][0]
    with pytest.warns(mocapkit.MocapWarning) as record:
        motion = mocapkit.read(path)
    assert motion.frame_count == 2
    w = [r.message for r in record if isinstance(r.message, mocapkit.MocapWarning)][0]
    assert str(w) == cli_warning and w.code == "BVH006" and w.line is not None
    assert cli("info", path, "--strict").returncode == 3
    with pytest.raises(mocapkit.InputError) as caught:
        mocapkit.read(path, strict=True)
    assert caught.value.code == "BVH006"


def test_a_lossy_write_under_strict_is_a_validation_error_and_writes_nothing(shared, tmp_path, cli):
    source = shared / "data" / "gltf" / "InterpolationTest" / "InterpolationTest.glb"
    scale_animation = 0  # "Step Scale": scales that BVH cannot carry
    out = tmp_path / "out.bvh"
    assert cli("convert", source, out, "--animation", scale_animation, "--strict").returncode == 1
    assert not out.exists()
    motion = mocapkit.read(source, animation=scale_animation)
    with pytest.raises(mocapkit.ValidationError):
        mocapkit.write(motion, out, strict=True)
    assert not out.exists()
    with pytest.warns(mocapkit.MocapWarning) as record:
        mocapkit.write(motion, out)
    assert out.exists() and any(r.message.code == "GEN004" for r in record)


def test_an_unwritable_format_is_refused_before_anything_is_written(walk, tmp_path):
    with pytest.raises(mocapkit.UsageError):
        mocapkit.write(walk, tmp_path / "out.xyz")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_leaves_an_existing_output_untouched(walk, tmp_path):
    out = tmp_path / "keep.bvh"
    out.write_text("previous")
    with pytest.raises(mocapkit.UsageError):
        mocapkit.write(walk, out, rotation_order="QXZ")
    assert out.read_text() == "previous"
    mocapkit.write(walk, out, rotation_order="XYZ")
    assert out.read_text().startswith("HIERARCHY")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.bvh"]  # no temporaries left


# ---- resample, retarget, diff -----------------------------------------------------------

def test_resample_keeps_rational_rates_and_round_trips_exactly(walk):
    up = mocapkit.resample(walk, 120)
    assert up.rate == 120 and up.frame_count == 241
    down = mocapkit.resample(up, "30")
    assert down.rate == 30 and down.frame_count == walk.frame_count
    np.testing.assert_array_equal(down.local_rotations, walk.local_rotations)
    ntsc = mocapkit.resample(walk, fractions.Fraction(30000, 1001))
    assert ntsc.rate == fractions.Fraction(30000, 1001)
    with pytest.raises(mocapkit.UsageError):
        mocapkit.resample(walk, 30, method="spline")


def test_diff_has_the_fields_of_the_cli_json(walk, demo_walk, tmp_path, cli):
    import json
    changed = walk.copy()
    q = changed.local_rotations
    angle = np.radians(1.0) / 2
    q[:, 5] = [np.sin(angle), 0.0, 0.0, np.cos(angle)]
    mocapkit.write(changed, tmp_path / "changed.bvh")
    ours = mocapkit.diff(demo_walk, tmp_path / "changed.bvh")
    run = cli("diff", demo_walk, tmp_path / "changed.bvh", "--json")
    assert run.returncode == 1
    theirs = json.loads(run.stdout)
    assert list(ours.keys()) == list(theirs.keys())
    assert ours["pass"] is False and not ours.passed and not ours
    assert ours.worst_joint == theirs["worst_joint"]
    assert ours.max["local_rotation_deg"] == pytest.approx(theirs["max"]["local_rotation_deg"], rel=1e-9)
    assert mocapkit.diff(walk, walk.copy()).passed


def test_retarget_onto_another_skeleton(shared):
    cmu = mocapkit.read(shared / "data" / "bvh" / "cmu_cgspeed" / "01_01.bvh", units="auto")
    target = mocapkit.read_mesh(shared / "data" / "body_models" / "makehuman" / "default.mhskel")
    moved = mocapkit.retarget(cmu, target)
    assert moved.joint_names == target.joint_names
    assert moved.frame_count == cmu.frame_count and moved.rate == cmu.rate
    report = moved.report
    assert report["root_scale"] > 0 and report["bone_directions"]["bones"] > 5
    assert report["bone_directions"]["mean_deg"] < 10
    with pytest.raises(mocapkit.UsageError):
        mocapkit.retarget(cmu, target, feet="glue")
    with pytest.raises(mocapkit.InputError) as caught:
        mocapkit.retarget(cmu, target, map={"joints": 5})
    assert caught.value.code == "RTG001"


# ---- skinning and caches ----------------------------------------------------------------

@pytest.fixture(scope="module")
def body(shared):
    return mocapkit.read_mesh(shared / "data" / "body_models" / "makehuman")


@pytest.fixture(scope="module")
def mh_walk(shared, body):
    """CMU 01_01 at 30 fps retargeted onto the MakeHuman skeleton: 688 frames of a walk."""
    cmu = mocapkit.read(shared / "data" / "bvh" / "cmu_cgspeed" / "01_01.bvh", units="auto")
    return mocapkit.retarget(mocapkit.resample(cmu, 30), body)


def test_skin_writes_into_the_array_it_returns(mh_walk, body):
    frames = mocapkit.skin(mh_walk, body, threads=1)
    assert frames.shape == (mh_walk.frame_count, body.vertex_count, 3) and frames.dtype == np.float32
    assert frames.flags.c_contiguous and np.isfinite(frames).all()
    out = np.empty_like(frames)
    returned = mocapkit.skin(mh_walk, body, out=out, threads=1)
    assert returned is out and np.shares_memory(returned, out)
    np.testing.assert_array_equal(out, frames)
    with pytest.raises(ValueError, match=re.escape("(F, V, 3)")):
        mocapkit.skin(mh_walk, body, out=np.empty(frames.shape, dtype=np.float64))
    with pytest.raises(ValueError, match=re.escape("(F, V, 3)")):
        mocapkit.skin(mh_walk, body, out=np.empty((2, body.vertex_count, 3), dtype=np.float32))


def test_skin_matches_the_cli_cache(body, shared, tmp_path, cli):
    motion = shared / "data" / "bvh" / "makehuman" / "face-poseunits.bvh"  # on the body's own skeleton
    out = tmp_path / "poses.pc2"
    run = cli("skin", motion, "--mesh", shared / "data" / "body_models" / "makehuman", "-o", out, "--method", "dqs")
    assert run.returncode == 0, run.stderr
    theirs, _ = mocapkit.read_cache(out)
    ours = mocapkit.skin(mocapkit.read(motion), body, method="dqs")
    np.testing.assert_array_equal(ours, theirs)


def test_skin_progress_and_methods(mh_walk, body):
    seen = []
    lbs = mocapkit.skin(mh_walk, body, rate=10, progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1][0] == seen[-1][1] == lbs.shape[0]
    dqs = mocapkit.skin(mh_walk, body, rate=10, method="dqs", precision="float")
    assert 0 < np.abs(dqs - lbs).max() < 0.1 * np.ptp(lbs[0], axis=0).max()
    positions, normals = mocapkit.skin(mh_walk, body, times=[0.0, 0.5], normals=True)
    assert positions.shape == normals.shape == (2, body.vertex_count, 3)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=2), 1.0, atol=1e-3)


def test_skin_releases_the_gil(mh_walk, body):
    # While one thread skins, this thread must keep running: with the GIL held for the call, its
    # loop would stop for the whole call.
    work = mocapkit.resample(mh_walk, 120)
    start = time.perf_counter()
    mocapkit.skin(work, body, threads=1)
    alone = time.perf_counter() - start
    done = threading.Event()
    thread = threading.Thread(target=lambda: (mocapkit.skin(work, body, threads=1), done.set()))
    thread.start()
    last, worst, ticks = time.perf_counter(), 0.0, 0
    while not done.is_set():
        now = time.perf_counter()
        worst, last, ticks = max(worst, now - last), now, ticks + 1
    thread.join()
    assert alone > 0.05, "the workload must be long enough to see a held GIL"
    assert ticks > 1000 and worst < 0.5 * alone, f"this thread stopped for {worst:.3f} s of a {alone:.3f} s call"


def test_caches_round_trip(mh_walk, body, tmp_path):
    frames = mocapkit.skin(mh_walk, body, rate=5)
    scale = np.abs(frames).max()
    # name written, name read back, options, tolerance relative to the coordinates
    cases = [("walk.pc2", "walk.pc2", {}, 0), ("walk.mdd", "walk.mdd", {}, 0),
             ("walk.obj", "walk.obj", {"mesh": body}, 1e-6), ("walk.exr", "walk.exr", {}, 0)]
    for written, read, options, tolerance in cases:
        mocapkit.write_cache(tmp_path / written, frames, 5, **options)
        back, times = mocapkit.read_cache(tmp_path / read, rate=5)
        assert back.shape == frames.shape, written
        np.testing.assert_allclose(back, frames, rtol=0, atol=tolerance * scale, err_msg=written)
        np.testing.assert_allclose(times, np.arange(frames.shape[0]) / 5, atol=1e-6, err_msg=written)


def test_mesh_fields(body):
    assert body.vertex_count == body.vertices.shape[0] and body.vertices.dtype == np.float32
    assert body.triangles.shape[1] == 3 and body.triangles.max() < body.vertex_count
    assert body.joint_names and "MakeHuman" in body.description


def test_docstrings_are_useful():
    for f in (mocapkit.read, mocapkit.write, mocapkit.resample, mocapkit.retarget, mocapkit.diff, mocapkit.read_mesh,
              mocapkit.skin, mocapkit.write_cache, mocapkit.read_cache, mocapkit.Motion.fk):
        assert f.__doc__ and len(f.__doc__) > 200, f
    assert "BVH" in mocapkit.read.__doc__ and "strict" in mocapkit.read.__doc__


@pytest.mark.parametrize("extension", [".glb", ".gltf", ".dae", ".fbx", ".amc"])
def test_written_files_read_back_within_the_diff_tolerances(demo_walk, tmp_path, extension):
    # FBX and Collada are read back through Assimp, glTF and ASF/AMC by mocapkit's own readers.
    walk = mocapkit.read(demo_walk, units="cm")
    out = tmp_path / ("walk" + extension)
    mocapkit.write(walk, out)
    back = mocapkit.read(out, **({"fps": walk.rate} if extension == ".amc" else {}))
    report = mocapkit.diff(walk, back)
    assert report.unmatched_a == [] and len(report.joints) == walk.joint_count  # every joint compared
    assert report.passed, (report.max, report.tolerance)
