# SPDX-License-Identifier: MIT
"""The README's Python tutorial runs as written (from a folder laid out like a clone: build/walk.bvh
as README command (1) writes it, ../shared beside it). Without matplotlib its plot calls go to a
stand-in, so that everything else still runs."""

import os
import pathlib
import re
import subprocess
import sys

from conftest import REPO

STUB = '''
import sys, types
try:
    import matplotlib
    matplotlib.use("Agg")
except ImportError:
    pyplot = types.ModuleType("matplotlib.pyplot")
    for name in ("plot", "xlabel", "ylabel", "savefig"):
        setattr(pyplot, name, lambda *a, **k: None)
    package = types.ModuleType("matplotlib")
    package.pyplot = pyplot
    sys.modules["matplotlib"], sys.modules["matplotlib.pyplot"] = package, pyplot
'''


def tutorial():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text[text.index("A tutorial:"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_tutorial_runs(tmp_path, shared, cli):
    clone = tmp_path / "clone"
    (clone / "build").mkdir(parents=True)
    (tmp_path / "shared").symlink_to(shared, target_is_directory=True)
    assert cli("demo", clone / "build" / "walk.bvh").returncode == 0
    run = subprocess.run([sys.executable, "-c", STUB + tutorial()], cwd=clone, capture_output=True, text=True,
                         env=dict(os.environ))
    assert run.returncode == 0, run.stderr
    assert (clone / "walk.pc2").stat().st_size > 1000 and (clone / "on_body.glb").exists()
    last = run.stdout.strip().splitlines()[-1].split()
    assert last[0] == "True" and last[-1] == "m", run.stdout
