# SPDX-License-Identifier: MIT
"""README's install step: `cmake --install BUILD --component python --prefix VENV` into a fresh
virtual environment (python3 -m venv --system-site-packages), imported offline from elsewhere."""

import os
import pathlib
import subprocess

import pytest


def test_installs_into_a_fresh_virtual_environment(tmp_path, demo_walk):
    build = os.environ.get("MOCAP_BUILD_DIR")
    if not build:
        pytest.skip("MOCAP_BUILD_DIR is not set (ctest sets it)")
    python = os.environ.get("MOCAP_PYTHON", "/usr/bin/python3")
    cmake = os.environ.get("MOCAP_CMAKE", "cmake")
    venv = tmp_path / "venv"
    subprocess.run([python, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)], check=True)
    subprocess.run([cmake, "--install", build, "--component", "python", "--prefix", str(venv)], check=True,
                   capture_output=True)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    code = ("import sys, mocapkit, numpy\n"
            "m = mocapkit.read(sys.argv[1])\n"
            "print(mocapkit.__file__)\n"
            "print(m.frame_count, m.fk().shape)\n"
            "mocapkit.write(m, sys.argv[2])\n"
            "print(mocapkit.read(sys.argv[2]).frame_count)\n"
            "print([l.split()[-1] for l in open('/proc/self/maps') if l.rstrip().endswith('mocap_assimp.so')][0])\n")
    # Collada goes through the Assimp module: the one installed beside the package is loaded, not
    # the build tree's.
    run = subprocess.run([str(venv / "bin" / "python"), "-c", code, str(demo_walk), str(tmp_path / "w.dae")],
                         cwd=tmp_path, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    module_file, shape, read_back, assimp_module = run.stdout.splitlines()
    assert pathlib.Path(module_file).resolve().is_relative_to(venv.resolve())
    assert shape == "61 (61, 21, 3)"
    assert read_back == "61"
    assert pathlib.Path(assimp_module) == pathlib.Path(module_file).resolve().parent / "mocap_assimp.so"
    stubs = pathlib.Path(module_file).parent / "__init__.pyi"
    assert stubs.exists() and (stubs.parent / "py.typed").exists()
