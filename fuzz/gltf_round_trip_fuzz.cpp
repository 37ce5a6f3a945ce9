// SPDX-License-Identifier: MIT
// glTF round trip: every accepted asset, sampled on its own key grid, written as GLB and read
// again, must give the same skeleton and clips (float32 precision: 1e-6 relative, 1e-6 rad),
// unless the writer refused or reported a loss.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "fuzz_limits.h"
#include "mocap/formats/gltf.h"
#include "round_trip.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  using namespace mocap::formats;
  GltfReadOptions options;
  options.limits = fuzz::FuzzLimits();
  options.allow_external_files = false;
  auto asset = ParseGltf(std::span<const uint8_t>(data, size), "fuzz.glb", "", options);
  if (!asset.ok()) return 0;
  auto first = ToCanonical(*asset.value, GltfCanonicalOptions{});
  if (!first.ok()) return 0;
  Diagnostics diagnostics;
  const std::string glb = WriteGlbBytes(first.value->skeleton, first.value->clips, {}, GltfWriteOptions{}, diagnostics);
  if (glb.empty() || diagnostics.HasErrors() || fuzz::ReportedLoss(diagnostics)) return 0;
  options.limits.max_bytes = std::max<uint64_t>(options.limits.max_bytes, glb.size());
  auto again = ParseGltf(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(glb.data()), glb.size()),
                         "written.glb", "", options);
  if (!again.ok()) fuzz::RoundTripFailure("glTF", again.diagnostics.FormatAll().c_str(), -1, -1, 0);
  auto second = ToCanonical(*again.value, GltfCanonicalOptions{});
  if (!second.ok()) fuzz::RoundTripFailure("glTF", second.diagnostics.FormatAll().c_str(), -1, -1, 0);
  if (first.value->clips.size() != second.value->clips.size()) fuzz::RoundTripFailure("glTF", "clip count", -1, -1, 0);
  static const Clip kNoClip;
  for (size_t c = 0; c < first.value->clips.size() || c == 0; ++c) {
    const bool has = c < first.value->clips.size();
    fuzz::ExpectSameMotion("glTF", first.value->skeleton, has ? first.value->clips[c] : kNoClip,
                           second.value->skeleton, has ? second.value->clips[c] : kNoClip, {1e-6, 1e-6});
  }
  return 0;
}
