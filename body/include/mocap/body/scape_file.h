// SPDX-License-Identifier: MIT
// The .scape model file, version 1: a small JSON header, then the model's arrays as little-endian
// binary. The factorization is not stored: ScapeSolver::Factor rebuilds it on load (tens of ms).
//
// Layout (every offset from the start of the file):
//   0        8 bytes   magic "MOCSCAPE"
//   8        u64       H, the byte length of the JSON header
//   16       H bytes   the JSON header (UTF-8, one object)
//   then     the arrays, in this order, each at the offset the header gives (the writer pads with
//            zeros to multiples of 8); the file ends where the last array ends:
//     template_positions  f64  3 V      xyz per vertex
//     triangles           u32  3 P      vertex indices
//     triangle_parts      u32  P        part indices
//     pose_regression     f64  63 P     per triangle 9 entries (row-major) x 7 coefficients
//     shape_mean          f64  9 P      per triangle S, row-major
//     shape_components    f64  9 P K    component-major
//     shape_variances     f64  K
// (f64 = IEEE 754 binary64, u32 = unsigned 32-bit; both little-endian; the layouts of
// scape_conventions.h.)
//
// The JSON header:
//   {"format": "mocap-scape", "version": 1,
//    "counts": {"vertices": V, "triangles": P, "parts": N, "joints": J, "shape_components": K},
//    "skeleton": {"coordinates": {"meters_per_unit": 0.1, "unit_origin": "declared", "up": "+y",
//                                 "forward": "+z", "handedness": "right", "axes_origin": "unknown"},
//                 "joints": [{"name": "root", "parent": -1, "translation": [x, y, z],
//                             "rotation": [x, y, z, w], "scale": [x, y, z]}, ...],
//                 "end_sites": [{"parent": 12, "offset": [x, y, z], "name": ""}, ...]},
//    "parts": [{"name": "upperarm.L", "driving_joint": 7, "regression_joints": [7, 8]}, ...],
//    "arrays": {"template_positions": {"type": "f64", "offset": 1234, "length": 321120}, ...}}
// Numbers are written as the shortest text that reads back as the same double, so a model
// survives a write and a read bit for bit.
//
// Reading refuses, with a located error: a wrong magic (byte 0) or header length (byte 8), JSON
// syntax errors (at their byte), a wrong format or missing member (its JSON pointer), a version
// other than 1 (kBodyModelVersion at /version), counts that disagree with an array's length or
// with the joints and parts listed (/arrays/NAME/length, /skeleton/joints, /parts), arrays out
// of order, overlapping or past the end of the file (/arrays/NAME/offset), trailing bytes (their
// offset), and every violation of the model's invariants (scape_model.h): a value in an array at
// its byte offset, a part at /parts/N, the skeleton at /skeleton. Counts are checked against the
// file's size before anything is allocated, so a header cannot make the reader allocate more than
// the file holds.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "mocap/base/diagnostics.h"
#include "mocap/base/limits.h"
#include "mocap/body/scape_model.h"

namespace mocap::body {

inline constexpr int kScapeFileVersion = 2;  // 2: twists against the adjacent part (scape_conventions.h)

// The file's bytes for a valid model; nullopt with the reason in `error` when the model is
// invalid or a name is not valid UTF-8 (JSON cannot hold it).
std::optional<std::string> EncodeScapeModel(const ScapeModel& model, std::string* error = nullptr);

// Writes `model` to `path` as one all-or-nothing output (base/atomic_output.h); false with a
// kBodyModelData (model) or kIo diagnostic.
bool WriteScapeModel(const ScapeModel& model, const std::string& path, Diagnostics& diagnostics);

// The model in `bytes` (see above); errors are located in `file_name`. `limits.max_bytes` bounds
// the input, `limits.max_joints` the skeleton (kLimitExceeded).
ParseResult<ScapeModel> ParseScapeModel(std::string_view bytes, std::string_view file_name, const Limits& limits = {});

// Reads `path` (kIo when it cannot be read) and parses it.
ParseResult<ScapeModel> LoadScapeModel(const std::string& path, const Limits& limits = {});

}  // namespace mocap::body
