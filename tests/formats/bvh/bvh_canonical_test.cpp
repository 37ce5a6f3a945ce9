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

}  // namespace
}  // namespace mocap::formats
