// SPDX-License-Identifier: MIT
// The canonical conversion composes the rotations of many frames at once, in loops the compiler
// vectorizes (and, on x86-64 Linux, compiles for AVX2 and AVX-512 beside the baseline, picked at
// run time). Whatever width runs, each rotation must be the one composed alone, bit for bit:
// the same operations in the same order, nothing fused into a multiply-add.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "mocap/formats/bvh.h"
#include "mocap/skeleton/conventions.h"
#include "mocap/skin/vector_math.h"
#include "test_data.h"

namespace mocap::formats {
namespace {

// Rotation r of `doc`'s frame f for joint j, composed alone in the listed order from the
// identity, normalized by the inverse square root of its squared norm, as the conversion
// defines it; the hemisphere is left to the caller.
Quat ComposedAlone(const BvhDocument& doc, size_t f, size_t j) {
  const BvhDocument::Joint& joint = doc.joints[j];
  double x = 0, y = 0, z = 0, w = 1;
  for (size_t k = 0; k < joint.channels.size(); ++k) {
    const BvhChannel channel = joint.channels[k];
    if (IsPositionChannel(channel)) continue;
    const double value = doc.motion[f * doc.channel_count + joint.first_channel + k];
    const double half = 0.5 * (value * kDegToRad);
    double s = 0, c = 0;
    skin::SinCos(std::span<const double>(&half, 1), &s, &c);
    const double qx = x, qy = y, qz = z, qw = w;
    switch (ChannelAxis(channel)) {
      case 0: x = c * qx + s * qw; y = c * qy + s * qz; z = c * qz - s * qy; w = c * qw - s * qx; break;
      case 1: x = c * qx - s * qz; y = c * qy + s * qw; z = c * qz + s * qx; w = c * qw - s * qy; break;
      default: x = c * qx + s * qy; y = c * qy - s * qx; z = c * qz + s * qw; w = c * qw - s * qz; break;
    }
  }
  const double norm = x * x + y * y + z * z + w * w;
  double inv = 0;
  skin::InverseSqrt(std::span<const double>(&norm, 1), &inv);
  return QuatFromXYZW(x * inv, y * inv, z * inv, w * inv);
}

bool SameBits(const Quat& a, const Quat& b) { return std::memcmp(a.coeffs().data(), b.coeffs().data(), 4 * sizeof(double)) == 0; }

// Every rotation and translation key of `doc`'s canonical clip against the one composed alone
// (each in the hemisphere of the frame before, as MakeHemisphereContinuous leaves it), on one
// thread and on two.
void ExpectComposedAlone(const BvhDocument& doc, const std::string& label) {
  for (int threads : {1, 2}) {
    const ParseResult<Motion> motion = ToCanonical(doc, label, ClipFrames::kAll, threads);
    ASSERT_TRUE(motion.ok()) << label << ": " << motion.diagnostics.FormatAll();
    const Clip& clip = motion.value->clip;
    ASSERT_EQ(clip.frame_count, doc.frame_count) << label;
    size_t differing = 0, first_f = 0, first_j = 0;
    std::vector<Quat> previous(doc.joints.size());
    for (size_t f = 0; f < static_cast<size_t>(doc.frame_count); ++f) {
      for (size_t j = 0; j < doc.joints.size(); ++j) {
        Quat q = ComposedAlone(doc, f, j);
        if (f > 0 && q.coeffs().dot(previous[j].coeffs()) < 0) q.coeffs() = -q.coeffs();
        previous[j] = q;
        const Quat& got = clip.rotations[clip.index(static_cast<int64_t>(f), static_cast<int32_t>(j))];
        if (!SameBits(q, got) && differing++ == 0) first_f = f, first_j = j;
        const BvhDocument::Joint& joint = doc.joints[j];
        for (size_t k = 0; k < joint.channels.size(); ++k) {
          if (!IsPositionChannel(joint.channels[k])) continue;
          const double value = doc.motion[f * doc.channel_count + joint.first_channel + k];
          const double key = clip.translation(static_cast<int64_t>(f), static_cast<int32_t>(j))[ChannelAxis(joint.channels[k])];
          EXPECT_EQ(std::memcmp(&value, &key, sizeof value), 0) << label << " frame " << f << " joint " << j;
        }
      }
    }
    EXPECT_EQ(differing, 0u) << label << " on " << threads << " thread(s): rotations not bit-identical to one composed alone, first at frame "
                             << first_f << " joint " << first_j;
  }
}

// A document of every rotation order (and orders of one and two axes), 1,000 frames (past the
// batches and ranges the conversion works in, and not a multiple of them) of angles in every
// range: small, a turn and more, -0, exact multiples of 90 degrees, near 1e6.
BvhDocument EveryOrderDocument() {
  const std::vector<std::vector<const char*>> layouts = {
      {"Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"},
      {"Xrotation", "Yrotation", "Zrotation"}, {"Xrotation", "Zrotation", "Yrotation"},
      {"Yrotation", "Xrotation", "Zrotation"}, {"Yrotation", "Zrotation", "Xrotation"},
      {"Zrotation", "Yrotation", "Xrotation"}, {"Zrotation", "Xrotation", "Yrotation"},
      {"Yrotation"}, {"Xrotation", "Zrotation"}, {"Zposition", "Xrotation", "Xposition", "Yrotation"}};
  std::string text = "HIERARCHY\n";
  for (size_t j = 0; j < layouts.size(); ++j) {
    text += j == 0 ? "ROOT J0\n{\n" : "JOINT J" + std::to_string(j) + "\n{\n";
    text += "OFFSET 1 2 3\nCHANNELS " + std::to_string(layouts[j].size());
    for (const char* c : layouts[j]) text += std::string(" ") + c;
    text += "\n";
  }
  text += "End Site\n{\nOFFSET 0 1 0\n}\n";
  for (size_t j = 0; j < layouts.size(); ++j) text += "}\n";
  constexpr int kFrames = 1000;
  text += "MOTION\nFrames: " + std::to_string(kFrames) + "\nFrame Time: 0.0083333\n";
  uint64_t state = 0x9e3779b97f4a7c15u;
  const char* special[] = {"-0", "0", "90", "-180", "270.000000", "360", "-720.5", "999999.9", "1e-300", "45"};
  for (int f = 0; f < kFrames; ++f) {
    for (const auto& layout : layouts) {
      for (size_t k = 0; k < layout.size(); ++k) {
        state = state * 6364136223846793005u + 1442695040888963407u;
        const uint32_t r = static_cast<uint32_t>(state >> 33);
        if (r % 7 == 0) {
          text += special[(r >> 3) % 10];
        } else {
          text += std::to_string(static_cast<double>(static_cast<int32_t>(r % 2000001) - 1000000) / 2777.0);
        }
        text += ' ';
      }
    }
    text += '\n';
  }
  BvhParseOptions options;
  ParseResult<BvhDocument> doc = ParseBvh(text, "every_order.bvh", options);
  EXPECT_TRUE(doc.ok()) << doc.diagnostics.FormatAll();
  return doc.ok() ? std::move(*doc.value) : BvhDocument{};
}

TEST(BvhCanonical, EveryRotationIsTheOneComposedAloneBitForBit) {
  const BvhDocument doc = EveryOrderDocument();
  ASSERT_EQ(doc.frame_count, 1000);
  ExpectComposedAlone(doc, "every_order.bvh");
}

TEST(BvhCanonical, EverySharedFileIsTheOneComposedAloneBitForBit) {
  MOCAP_REQUIRE_SHARED();
  const auto files = test::FilesWithExtension(test::SharedData() / "bvh", ".bvh");
  ASSERT_FALSE(files.empty());
  for (const std::filesystem::path& path : files) {
    const std::string text = test::ReadText(path);
    BvhParseOptions options;
    ParseResult<BvhDocument> doc = ParseBvh(text, path.filename().string(), options);
    if (!doc.ok()) continue;  // the files that do not load are the conformance tests' business
    ExpectComposedAlone(*doc.value, path.filename().string());
  }
}

// The warnings of rotations beyond 1e6 degrees are the same however the frames are converted
// (noted in the conversion itself when every frame is converted, by a scan otherwise, by the
// parser for a document of the first row alone): one per joint, at its earliest such frame,
// in frame order; none for a huge translation. Huge values sit in every range and batch
// position, at the ends, and in several channels of one joint.
TEST(BvhCanonical, ExtremeRotationWarningsDoNotDependOnHowFramesAreConverted) {
  std::string text =
      "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "JOINT A\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "JOINT B\n{\nOFFSET 0 1 0\nCHANNELS 3 Xrotation Yrotation Zrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\n}\n";
  constexpr int kFrames = 3001;
  text += "MOTION\nFrames: " + std::to_string(kFrames) + "\nFrame Time: 0.01\n";
  // (frame, channel, value): channel 0 is a translation; joint A's channels are 6-8, B's 9-11.
  struct Huge {
    int frame, channel;
    const char* value;
  };
  const std::vector<Huge> huge = {{5, 0, "5e9"},      {2999, 4, "-3e7"},  {3000, 3, "1000000.5"}, {64, 7, "2e6"},
                                  {63, 8, "-2e6"},    {1500, 9, "4e8"},   {1500, 11, "5e8"},      {17, 10, "1e6"},
                                  {2000, 10, "-7e6"}, {127, 9, "1e300"}};
  for (int f = 0; f < kFrames; ++f) {
    for (int c = 0; c < 12; ++c) {
      std::string v = std::to_string((f * 7 + c * 13) % 360 - 180);
      for (const Huge& h : huge) {
        if (h.frame == f && h.channel == c) v = h.value;
      }
      text += v + (c == 11 ? "\n" : " ");
    }
  }
  // Expected: Hips (channels 3-5) at 2999, A (6-8) at 63, B (9-11) at 127; frame order.
  BvhParseOptions whole_rows, first_row;
  first_row.rows = ClipFrames::kFirst;
  const ParseResult<BvhDocument> doc = ParseBvh(text, "huge.bvh", whole_rows);
  const ParseResult<BvhDocument> first_doc = ParseBvh(text, "huge.bvh", first_row);
  ASSERT_TRUE(doc.ok() && first_doc.ok()) << doc.diagnostics.FormatAll();
  std::vector<std::string> reports;
  for (int threads : {1, 2, 3}) {
    reports.push_back(ToCanonical(*doc.value, "huge.bvh", ClipFrames::kAll, threads).diagnostics.FormatAll());
    reports.push_back(ToCanonical(*doc.value, "huge.bvh", ClipFrames::kFirst, threads).diagnostics.FormatAll());
    reports.push_back(ToCanonical(*first_doc.value, "huge.bvh", ClipFrames::kFirst, threads).diagnostics.FormatAll());
    BvhDocument consumed = *doc.value;
    reports.push_back(ToCanonical(std::move(consumed), "huge.bvh", ClipFrames::kAll, threads).diagnostics.FormatAll());
  }
  const std::string& expected = reports[0];
  const size_t a = expected.find("joint 'A' frame 63: rotation of -2e+06");
  const size_t b = expected.find("joint 'B' frame 127: rotation of 1e+300");
  const size_t hips = expected.find("joint 'Hips' frame 2999: rotation of -3e+07");
  EXPECT_TRUE(a != std::string::npos && b != std::string::npos && hips != std::string::npos) << expected;
  EXPECT_TRUE(a < b && b < hips) << expected;
  size_t warnings = 0;
  for (size_t at = expected.find("beyond 1e6"); at != std::string::npos; at = expected.find("beyond 1e6", at + 1)) ++warnings;
  EXPECT_EQ(warnings, 3u) << expected;
  for (size_t i = 1; i < reports.size(); ++i) EXPECT_EQ(reports[i], expected) << "variant " << i;
}

}  // namespace
}  // namespace mocap::formats
