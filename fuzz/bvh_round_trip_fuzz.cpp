// SPDX-License-Identifier: MIT
// BVH round trip: every accepted input, written back with its own channel layout and read
// again, must give the same canonical motion (names, parents, frames, local values within
// 1e-9 relative and 1e-7 rad), unless the writer reported a loss.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_limits.h"
#include "mocap/formats/bvh.h"
#include "round_trip.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  using namespace mocap::formats;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  BvhParseOptions options;
  options.limits = fuzz::FuzzLimits();
  auto doc = ParseBvh(text, "fuzz.bvh", options);
  if (!doc.ok()) return 0;
  auto first = ToCanonical(*doc.value, "fuzz.bvh");
  if (!first.ok()) return 0;
  BvhFromCanonicalOptions back;
  back.layout = &*doc.value;
  Diagnostics diagnostics;
  const std::string written = WriteBvh(FromCanonical(*first.value, back, diagnostics));
  if (diagnostics.HasErrors() || fuzz::ReportedLoss(diagnostics)) return 0;
  // The written file may be larger than the input (shortest doubles of re-solved angles).
  options.limits.max_bytes = std::max<uint64_t>(options.limits.max_bytes, written.size());
  auto again = ParseBvh(written, "written.bvh", options);
  if (!again.ok()) fuzz::RoundTripFailure("BVH", again.diagnostics.FormatAll().c_str(), -1, -1, 0);
  auto second = ToCanonical(*again.value, "written.bvh");
  if (!second.ok()) fuzz::RoundTripFailure("BVH", second.diagnostics.FormatAll().c_str(), -1, -1, 0);
  fuzz::ExpectSameMotion("BVH", first.value->skeleton, first.value->clip, second.value->skeleton, second.value->clip,
                         {1e-9, 1e-7});
  return 0;
}
