// SPDX-License-Identifier: MIT
// The body commands' small files (mocap::body, body_files.h). The first byte picks the reader:
// 0 shape coefficients (COEFFS.json), 1 vertex pairs as JSON, 2 vertex pairs as .cons text,
// 3 the scape synth manifest; the rest is the file.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mocap/body/body_files.h"

namespace {

// What a reader returns on success holds what the header promises; a break of that traps.
void Check(bool ok) {
  if (!ok) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  using namespace mocap::body;
  switch (data[0] % 4) {
    case 0: {
      const auto c = ParseScapeCoefficients(text, "fuzz.json");
      Check(c.value.has_value() != c.diagnostics.HasErrors());
      if (!c.value) break;
      for (double b : c.value->shape) Check(std::isfinite(b));
      Check(c.value->pose_joints.size() == c.value->pose_rotations.size());
      for (const mocap::Quat& q : c.value->pose_rotations) Check(std::abs(q.norm() - 1) < 1e-9);
      if (c.value->placement) Check(c.value->placement->rotation.determinant() > 0);
      break;
    }
    case 1:
    case 2: {
      const auto p = ParseVertexPairs(text, data[0] % 4 == 1 ? "fuzz.json" : "fuzz.cons");
      Check(p.value.has_value() != p.diagnostics.HasErrors());
      if (p.value) Check(p.value->pairs.size() == p.value->where.size());
      break;
    }
    default: {
      const auto m = ParseSynthManifest(text, "manifest.json");
      Check(m.value.has_value() != m.diagnostics.HasErrors());
      if (!m.value) break;
      for (const SynthManifestPose& pose : m.value->poses) {
        Check(pose.rotations.empty() || pose.rotations.size() == m.value->joints.size());
        for (const mocap::Quat& q : pose.rotations) Check(std::abs(q.norm() - 1) < 1e-9);
      }
    }
  }
  return 0;
}
