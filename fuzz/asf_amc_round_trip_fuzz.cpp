// SPDX-License-Identifier: MIT
// ASF/AMC round trip: the input is an ASF, optionally followed by a NUL and an AMC. Every
// accepted pair, written back with its own ASF as layout and read again, must give the same
// canonical motion (the writer rounds to 1e-10 degrees and length units), unless the writer
// reported a loss.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_limits.h"
#include "mocap/formats/asf_amc.h"
#include "round_trip.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mocap;
  using namespace mocap::formats;
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  const size_t split = all.find('\0');
  AsfAmcParseOptions options;
  options.limits = fuzz::FuzzLimits();
  const FrameRate rate = FrameRate::Rational(120, 1);
  auto asf = ParseAsf(all.substr(0, split), "fuzz.asf", options);
  if (!asf.ok()) return 0;
  std::optional<AmcDocument> amc;
  if (split != std::string_view::npos) {
    auto parsed = ParseAmc(all.substr(split + 1), "fuzz.amc", *asf.value, options);
    if (!parsed.ok()) return 0;
    amc = std::move(parsed.value);
  }
  auto first = ToCanonical(*asf.value, amc ? &*amc : nullptr, rate, "fuzz.asf");
  if (!first.ok()) return 0;
  AsfFromCanonicalOptions back;
  back.layout = &*asf.value;
  Diagnostics diagnostics;
  const AsfAmcDocuments docs = FromCanonical(*first.value, back, diagnostics);
  if (diagnostics.HasErrors() || fuzz::ReportedLoss(diagnostics)) return 0;
  const std::string asf_text = WriteAsf(docs.asf), amc_text = WriteAmc(docs.amc);
  options.limits.max_bytes = std::max<uint64_t>(options.limits.max_bytes, std::max(asf_text.size(), amc_text.size()));
  auto asf2 = ParseAsf(asf_text, "written.asf", options);
  if (!asf2.ok()) fuzz::RoundTripFailure("ASF", asf2.diagnostics.FormatAll().c_str(), -1, -1, 0);
  auto amc2 = ParseAmc(amc_text, "written.amc", *asf2.value, options);
  if (!amc2.ok()) fuzz::RoundTripFailure("AMC", amc2.diagnostics.FormatAll().c_str(), -1, -1, 0);
  auto second = ToCanonical(*asf2.value, &*amc2.value, rate, "written.asf");
  if (!second.ok()) fuzz::RoundTripFailure("ASF/AMC", second.diagnostics.FormatAll().c_str(), -1, -1, 0);
  // Without an AMC the first motion has the rest pose only; the written AMC holds that pose.
  if (!amc) {
    fuzz::ExpectSameMotion("ASF", first.value->skeleton, first.value->clip, second.value->skeleton,
                           first.value->clip, {1e-9, 1e-9});
    return 0;
  }
  fuzz::ExpectSameMotion("ASF/AMC", first.value->skeleton, first.value->clip, second.value->skeleton,
                         second.value->clip, {1e-9, 1e-9});
  return 0;
}
