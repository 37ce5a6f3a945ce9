// SPDX-License-Identifier: MIT
// Truncation and byte-patch loops over small ASF/AMC seeds: every input ends in a result or a
// diagnostic, never a crash (also run under ASan/UBSan).
#include <gtest/gtest.h>

#include <string>

#include "mocap/formats/asf_amc.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

std::string Seed(const char* name) { return test::ReadText(test::OwnData() / "asf_amc" / name); }

// A parse result is consistent: a value exactly when there is no error.
template <class T>
::testing::AssertionResult Consistent(const ParseResult<T>& r) {
  if (r.value.has_value() == !r.diagnostics.HasErrors()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "value present: " << r.value.has_value() << ", errors: " << r.diagnostics.error_count();
}

size_t TrimmedSize(const std::string& s) {
  size_t n = s.size();
  while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == ' ' || s[n - 1] == '\r')) --n;
  return n;
}

TEST(AsfRobustness, EveryTruncatedPrefixIsReported) {
  for (const char* name : {"unusual_root.asf", "lower_case_axis_first.asf", "out_of_order_hierarchy.asf"}) {
    const std::string seed = Seed(name);
    for (size_t n = 0; n < TrimmedSize(seed); ++n) {
      auto r = ParseAsf(seed.substr(0, n), name, {});
      ASSERT_TRUE(Consistent(r)) << name << " prefix " << n;
      EXPECT_FALSE(r.diagnostics.empty()) << name << " prefix " << n << " parsed silently";
      if (r.ok()) {
        auto m = ToCanonical(*r.value, nullptr, FrameRate::Rational(120, 1));
        EXPECT_TRUE(Consistent(m));
      }
    }
  }
}

TEST(AmcRobustness, TruncationLosesAtMostTheCutNumber) {
  const std::string asf_text = Seed("unusual_root.asf");
  auto asf = ParseAsf(asf_text, "unusual_root.asf", {});
  ASSERT_TRUE(asf.ok());
  const std::string seed = Seed("unusual_root.amc");
  auto full = ParseAmc(seed, "full.amc", *asf.value, {});
  ASSERT_TRUE(full.ok());
  for (size_t n = 0; n < seed.size(); ++n) {
    auto r = ParseAmc(seed.substr(0, n), "cut.amc", *asf.value, {});
    ASSERT_TRUE(Consistent(r)) << "prefix " << n;
    if (!r.ok() || !r.diagnostics.empty()) continue;
    // Silent success: only complete frames, and at most one number (the cut one) differs.
    ASSERT_LE(r.value->frame_count(), full.value->frame_count());
    size_t differing = 0;
    for (size_t i = 0; i < r.value->values.size(); ++i) differing += r.value->values[i] != full.value->values[i];
    EXPECT_LE(differing, 1u) << "prefix " << n;
    auto m = ToCanonical(*asf.value, &*r.value, FrameRate::Rational(120, 1));
    EXPECT_TRUE(m.ok()) << m.diagnostics.FormatAll();
  }
}

TEST(AsfAmcRobustness, PatchingAnyByteNeverCrashes) {
  const std::string asf_seed = Seed("unusual_root.asf");
  const std::string amc_seed = Seed("unusual_root.amc");
  auto good_asf = ParseAsf(asf_seed, "seed.asf", {});
  ASSERT_TRUE(good_asf.ok());
  const char kPatches[] = {'\0', 'x', '(', ')', '9', ' ', '\n', '-', ':', '#', '.', 'e'};
  size_t ok = 0, failed = 0;
  for (size_t i = 0; i < asf_seed.size(); ++i) {
    for (char c : kPatches) {
      std::string text = asf_seed;
      text[i] = c;
      auto r = ParseAsf(text, "patched.asf", {});
      ASSERT_TRUE(Consistent(r)) << "byte " << i;
      if (!r.ok()) {
        ++failed;
        continue;
      }
      ++ok;
      auto amc = ParseAmc(amc_seed, "seed.amc", *r.value, {});
      ASSERT_TRUE(Consistent(amc));
      auto m = ToCanonical(*r.value, amc.ok() ? &*amc.value : nullptr, FrameRate::Rational(120, 1));
      ASSERT_TRUE(Consistent(m));
      if (m.ok()) {
        Diagnostics d;
        AsfFromCanonicalOptions fo;
        fo.layout = &*r.value;
        const AsfAmcDocuments docs = FromCanonical(*m.value, fo, d);
        WriteAsf(docs.asf);
        WriteAmc(docs.amc);
      }
    }
  }
  for (size_t i = 0; i < amc_seed.size(); ++i) {
    for (char c : kPatches) {
      std::string text = amc_seed;
      text[i] = c;
      auto r = ParseAmc(text, "patched.amc", *good_asf.value, {});
      ASSERT_TRUE(Consistent(r)) << "byte " << i;
      (r.ok() ? ok : failed) += 1;
      if (r.ok()) {
        auto m = ToCanonical(*good_asf.value, &*r.value, FrameRate::Rational(120, 1));
        ASSERT_TRUE(Consistent(m));
      }
    }
  }
  // Both outcomes occur: the loop exercises the error paths and the success paths.
  EXPECT_GT(ok, 0u);
  EXPECT_GT(failed, 0u);
}

// The parse for `info` and `validate` (ClipFrames::kFirst: every frame read, the first alone
// stored) of every patched and truncated AMC: the whole parse's outcome and diagnostics, item for
// item, its frame count and its first frame's values. The seed's frames are repeated so that
// frames past the second go through the faster path as well.
TEST(AsfAmcRobustness, FirstFrameParseOfPatchedAmcsMatchesTheWholeParse) {
  auto asf = ParseAsf(Seed("lower_case_axis_first.asf"), "seed.asf", {});
  ASSERT_TRUE(asf.ok()) << asf.diagnostics.FormatAll();
  const std::string one = Seed("lower_case_axis_first.amc");
  const std::string frame2 = one.substr(one.find("\n2\n") + 3);
  const std::string seed = one + "3\n" + frame2 + "4\n" + frame2;
  AsfAmcParseOptions first_only;
  first_only.frames = ClipFrames::kFirst;
  size_t ok = 0, failed = 0, compared_values = 0;
  auto check = [&](const std::string& text, const std::string& what) {
    const auto whole = ParseAmc(text, "p.amc", *asf.value, {});
    const auto first = ParseAmc(text, "p.amc", *asf.value, first_only);
    ASSERT_TRUE(Consistent(first)) << what;
    ASSERT_EQ(first.ok(), whole.ok()) << what;
    ASSERT_EQ(first.diagnostics.FormatAll(), whole.diagnostics.FormatAll()) << what;
    if (!whole.ok()) {
      ++failed;
      return;
    }
    ++ok;
    ASSERT_EQ(first.value->frame_count(), whole.value->frame_count()) << what;
    ASSERT_EQ(first.value->values.size(), whole.value->values_per_frame) << what;
    for (size_t i = 0; i < first.value->values.size(); ++i) {
      ASSERT_EQ(first.value->values[i], whole.value->values[i]) << what << " value " << i;
      ++compared_values;
    }
  };
  const char kPatches[] = {'\0', 'x', '9', ' ', '\n', '\r', '-', ':', '#', '.', 'e'};
  for (size_t i = 0; i < seed.size(); ++i) {
    for (char c : kPatches) {
      std::string text = seed;
      text[i] = c;
      check(text, "byte " + std::to_string(i) + " = " + std::to_string(static_cast<int>(c)));
    }
  }
  for (size_t n = 0; n < seed.size(); ++n) check(seed.substr(0, n), "prefix " + std::to_string(n));
  EXPECT_GT(ok, 100u);
  EXPECT_GT(failed, 100u);
  EXPECT_GT(compared_values, 1000u);
}

TEST(AsfAmcRobustness, TrailingGarbageIsReported) {
  auto asf = ParseAsf(Seed("unusual_root.asf") + "garbage here\n", "g.asf", {});
  EXPECT_FALSE(asf.ok());
  auto good = ParseAsf(Seed("unusual_root.asf"), "g.asf", {});
  auto amc = ParseAmc(Seed("unusual_root.amc") + "\x01\x02 zz\n", "g.amc", *good.value, {});
  EXPECT_FALSE(amc.ok());
}

}  // namespace
}  // namespace mocap::formats
