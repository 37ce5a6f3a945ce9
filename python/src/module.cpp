// SPDX-License-Identifier: MIT
// The mocapkit._mocapkit extension module; mocapkit/__init__.py re-exports it.
#include "bindings.h"

PYBIND11_MODULE(_mocapkit, m) {
  m.doc() = "mocapkit: motion-capture conversion, forward kinematics, retargeting and skinning (C++ core).";
  mocap::python::BindErrors(m);
  mocap::python::BindMotion(m);
  mocap::python::BindMesh(m);
}
