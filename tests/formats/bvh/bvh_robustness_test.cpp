// SPDX-License-Identifier: MIT
// Mutation loops over the BVH reader (after ufbx): every truncated prefix and every byte patched
// with {+1, -1, 0x00, 0xFF}. Each run must end in a document or in errors, never a crash; a
// document that parses must convert, write and re-parse to the same bytes.
#include <gtest/gtest.h>

#include "mocap/formats/bvh.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

// Returns true when the text parsed; checks the invariants either way.
bool Exercise(const std::string& text, const std::string& label) {
  ParseResult<BvhDocument> parsed = ParseBvh(text, label, {});
  if (!parsed.value) {
    EXPECT_TRUE(parsed.diagnostics.HasErrors()) << label;
    for (const Diagnostic& d : parsed.diagnostics.items()) {
      if (d.severity == Severity::kError) {
        EXPECT_TRUE(d.where.line > 0) << label << ": unlocated " << d.Format();
      }
    }
    return false;
  }
  const BvhDocument& doc = *parsed.value;
  EXPECT_EQ(doc.motion.size(), static_cast<size_t>(doc.frame_count) * doc.channel_count) << label;
  ParseResult<Motion> canonical = ToCanonical(doc, label);
  EXPECT_TRUE(canonical.value.has_value()) << label << canonical.diagnostics.FormatAll();
  if (canonical.value) {
    EXPECT_EQ(canonical.value->clip.Validate(canonical.value->skeleton), "") << label;
  }
  const std::string written = WriteBvh(doc);
  ParseResult<BvhDocument> again = ParseBvh(written, label + " (rewritten)", {});
  EXPECT_TRUE(again.value.has_value()) << label << again.diagnostics.FormatAll();
  if (again.value) {
    EXPECT_EQ(WriteBvh(*again.value), written) << label;
  }
  return true;
}

void TruncationLoop(const std::filesystem::path& path, size_t step) {
  const std::string text = test::ReadText(path);
  ASSERT_FALSE(text.empty()) << path;
  size_t parsed = 0, runs = 0;
  for (size_t n = 0; n <= text.size(); n += (n + step > text.size() && n != text.size()) ? text.size() - n : step) {
    parsed += Exercise(text.substr(0, n), path.filename().string() + " prefix " + std::to_string(n)) ? 1 : 0;
    ++runs;
    if (n == text.size()) break;
  }
  EXPECT_TRUE(Exercise(text, path.filename().string()));
  std::printf("[ truncate ] %s: %zu prefixes, %zu parsed\n", path.filename().string().c_str(), runs, parsed);
}

TEST(BvhRobustness, EveryTruncatedPrefixOfSmallFiles) {
  TruncationLoop(test::OwnData() / "bvh" / "several_roots.bvh", 1);
  TruncationLoop(test::OwnData() / "bvh" / "rotation_orders.bvh", 1);
}

TEST(BvhRobustness, EveryTruncatedPrefixOfSharedSeed) {
  MOCAP_REQUIRE_SHARED();
  TruncationLoop(test::SharedData() / "bvh" / "pybvh" / "rotation_first_root.bvh", 1);
  TruncationLoop(test::SharedData() / "bvh" / "bandai_namco" / "dataset-2_wave-left-hand_active_011.bvh", 13);
}

void PatchLoop(const std::filesystem::path& path) {
  const std::string seed = test::ReadText(path);
  ASSERT_FALSE(seed.empty());
  size_t parsed = 0;
  for (size_t i = 0; i < seed.size(); ++i) {
    const unsigned char original = static_cast<unsigned char>(seed[i]);
    for (const unsigned char value : {static_cast<unsigned char>(original + 1), static_cast<unsigned char>(original - 1),
                                      static_cast<unsigned char>(0x00), static_cast<unsigned char>(0xFF)}) {
      std::string text = seed;
      text[i] = static_cast<char>(value);
      parsed += Exercise(text, path.filename().string() + " byte " + std::to_string(i) + "=" + std::to_string(value)) ? 1 : 0;
    }
  }
  std::printf("[ patch    ] %s: %zu variants, %zu parsed\n", path.filename().string().c_str(), seed.size() * 4, parsed);
}

TEST(BvhRobustness, EveryBytePatchOfSmallSeeds) {
  PatchLoop(test::OwnData() / "bvh" / "several_roots_crlf.bvh");
  PatchLoop(test::OwnData() / "bvh" / "partial_channels.bvh");
}

TEST(BvhRobustness, EveryBytePatchOfSharedSeed) {
  MOCAP_REQUIRE_SHARED();
  PatchLoop(test::SharedData() / "bvh" / "pybvh" / "rotation_first_root.bvh");
}

TEST(BvhRobustness, TrailingBytes) {
  const std::string base = test::ReadText(test::OwnData() / "bvh" / "several_roots.bvh");
  for (const char* tail : {"x", "}", "1 2", "\x01", "HIERARCHY", "\n\n\n", "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"}) {
    Exercise(base + tail, std::string("tail ") + tail);
  }
}

}  // namespace
}  // namespace mocap::formats
