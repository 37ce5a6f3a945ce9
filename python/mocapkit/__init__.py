# SPDX-License-Identifier: MIT
"""mocapkit: motion-capture conversion, forward kinematics, retargeting and skinning.

The Python face of the mocapkit C++ suite (the ``mocap`` CLI's libraries): the same readers,
limits, diagnostics and numbers as the CLI.

    import mocapkit
    walk = mocapkit.read("walk.bvh")
    positions = walk.fk()                    # F x J x 3 world positions
    body = mocapkit.read_mesh("makehuman/")  # a skinned mesh
    frames = mocapkit.skin(walk, body)       # F x V x 3 float32
    mocapkit.write_cache("walk.pc2", frames, walk.rate)

Errors raise :class:`Error` (subclasses per CLI exit code), warnings go through the warnings
module as :class:`MocapWarning`; both carry ``code``, ``file``, ``line`` and ``column``.
"""

from ._errors import Error, FileError, InputError, MocapWarning, UsageError, ValidationError
from ._mocapkit import Mesh, Motion, diff, read, read_cache, read_mesh, resample, retarget, skin, write, write_cache
from ._results import DiffResult

__all__ = [
    "DiffResult", "Error", "FileError", "InputError", "Mesh", "MocapWarning", "Motion", "UsageError",
    "ValidationError", "diff", "read", "read_cache", "read_mesh", "resample", "retarget", "skin", "write",
    "write_cache",
]
__version__ = "0.1.0"
