// SPDX-License-Identifier: MIT
// What the binding files of the mocapkit module share: the Python face of a motion, and how
// diagnostics become mocapkit.Error exceptions and mocapkit.Warning warnings.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <optional>
#include <string>

#include "mocap/base/atomic_output.h"
#include "mocap/base/diagnostics.h"
#include "mocap/frontend/exit_codes.h"
#include "mocap/formats/motion_file.h"
#include "mocap/frontend/coordinates.h"
#include "mocap/skeleton/clip.h"

namespace mocap::python {

namespace py = pybind11;

// A motion as Python holds it: the canonical skeleton and clip, and what its file said (kept so
// that writing it back keeps the source's channel layout).
struct PyMotion {
  Motion motion;
  formats::SourceInfo source;
  bool has_source = false;          // `source` describes `motion`'s skeleton
  std::string path;                 // the file it was read from, or empty
  std::optional<std::string> report_json;  // retarget: the mapping and quality report
};
using MotionHandle = std::shared_ptr<PyMotion>;

// A failed call: raised in Python as the mocapkit.Error subclass of `exit_code` (1 ValidationError,
// 2 UsageError, 3 InputError, 4 FileError), carrying the first error's code and location.
struct CallError {
  int exit_code = 3;
  std::string message;              // the CLI's line: "file:line:col: error[CODE]: message"
  std::optional<Diagnostic> first;  // the first error, when a diagnostic caused it
  Diagnostics all;                  // every diagnostic of the call
};

// Throws CallError for `diagnostics` (which must hold an error) with `exit_code`.
[[noreturn]] void ThrowDiagnostics(const Diagnostics& diagnostics, int exit_code);
// Throws CallError of class `exit_code` without a diagnostic (a usage error, a refused option).
[[noreturn]] void ThrowMessage(int exit_code, const std::string& message);
// Issues every warning of `diagnostics` through Python's warnings module as mocapkit.Warning
// (with the GIL held). A warnings filter set to "error" turns them into exceptions there.
void EmitWarnings(const Diagnostics& diagnostics);

// A frame rate given as int, float, fractions.Fraction or text ("30000/1001"); UsageError otherwise.
FrameRate RateFrom(const py::handle& rate);

// `path` as str: str, bytes or os.PathLike.
std::string PathText(const py::handle& path);

// The options of mocapkit.read.
struct ReadArgs {
  formats::LoadOptions options;
  frontend::CoordinateTexts coordinates;
};
// Reads a motion file (mocapkit.read): errors raised, warnings issued, the GIL released.
MotionHandle ReadMotion(const std::string& path, const ReadArgs& args);
// The skeleton a motion is retargeted onto: a Motion's, a Mesh's (mocapkit.read_mesh), or a
// file's (a motion file, or a MakeHuman .mhskel or folder, read as read_mesh reads it). `name`
// gets the file it came from (the location of retargeting diagnostics).
Skeleton TargetSkeleton(const py::object& target, std::string& name);

// Runs `write` inside one output transaction, committed only when it reports no error (under
// `strict`, a lossy write is an error): the files appear together or not at all.
template <typename Write>
void Transactional(bool strict, Write&& write) {
  Diagnostics diagnostics;
  {
    py::gil_scoped_release release;
    OutputTransaction transaction;
    {
      CurrentOutputScope scope(transaction);
      write(diagnostics);
    }
    if (strict) diagnostics.PromoteWarningsIfLossy();
    if (!diagnostics.HasErrors()) transaction.Commit(diagnostics);
  }
  if (diagnostics.HasErrors()) ThrowDiagnostics(diagnostics, frontend::ExitCodeFor(diagnostics));
  EmitWarnings(diagnostics);
}

// The binding parts, each in its own file.
void BindErrors(py::module_& m);
void BindMotion(py::module_& m);
void BindMesh(py::module_& m);

}  // namespace mocap::python
