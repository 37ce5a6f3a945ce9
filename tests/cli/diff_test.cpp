// SPDX-License-Identifier: MIT
// mocap diff: exact zero on identical input, localized report on a one-joint change.
#include <gtest/gtest.h>

#include "cli_run.h"
#include "mocap/formats/bvh.h"

namespace mocap::test {
namespace {

std::filesystem::path Seed() { return SharedData() / "bvh" / "pybvh" / "bvh_example.bvh"; }

// Writes a copy of the seed where the first listed rotation channel of `joint` is offset by
// `degrees` in every frame. That channel is the outermost factor of the joint's rotation, so
// the local rotation changes by exactly that geodesic angle.
std::filesystem::path WriteRotatedCopy(const std::filesystem::path& dir, const std::string& joint, double degrees) {
  const std::string text = ReadText(Seed());
  auto parsed = formats::ParseBvh(text, "seed.bvh", {});
  EXPECT_TRUE(parsed.ok());
  formats::BvhDocument doc = *parsed.value;
  for (const auto& j : doc.joints) {
    if (j.name != joint) continue;
    for (size_t c = 0; c < j.channels.size(); ++c) {
      const auto ch = j.channels[c];
      if (ch != formats::BvhChannel::kXrotation && ch != formats::BvhChannel::kYrotation && ch != formats::BvhChannel::kZrotation)
        continue;
      for (int64_t f = 0; f < doc.frame_count; ++f) doc.motion[static_cast<size_t>(f) * doc.channel_count + j.first_channel + c] += degrees;
      break;
    }
  }
  const auto out = dir / "rotated.bvh";
  mocap::Diagnostics diagnostics;
  EXPECT_TRUE(mocap::WriteFileBytes(out.string(), formats::WriteBvh(doc), diagnostics));
  return out;
}

TEST(CliDiff, FileAgainstItselfIsExactlyZero) {
  MOCAP_REQUIRE_SHARED();
  const CliRun run = RunMocap("diff " + ShellQuote(Seed()) + " " + ShellQuote(Seed()) + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  const auto j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_TRUE(j["pass"].get<bool>());
  EXPECT_EQ(j["max"]["position"].get<double>(), 0.0);
  EXPECT_EQ(j["max"]["world_rotation_deg"].get<double>(), 0.0);
  EXPECT_EQ(j["max"]["local_rotation_deg"].get<double>(), 0.0);
  EXPECT_EQ(j["max"]["virtual_vertex"].get<double>(), 0.0);
  EXPECT_GT(j["frames_compared"].get<int>(), 10);
}

TEST(CliDiff, OneJointRotatedByOneDegreeIsFoundAndFails) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("diff");
  const auto parsed = formats::ParseBvh(ReadText(Seed()), "seed.bvh", {});
  ASSERT_TRUE(parsed.ok());
  const std::string joint = parsed.value->joints[3].name;
  const auto rotated = WriteRotatedCopy(dir.path, joint, 1.0);
  const CliRun run = RunMocap("diff " + ShellQuote(Seed()) + " " + ShellQuote(rotated) + " --json --tolerance 1e-6");
  EXPECT_EQ(run.code, 1) << run.out << run.err;
  const auto j = ParseJson(run.out);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_FALSE(j["pass"].get<bool>());
  EXPECT_EQ(j["worst_joint"].get<std::string>(), joint);
  // Printed values are rounded to 4 decimals in the BVH, so 1 degree up to 1e-6.
  EXPECT_NEAR(j["max"]["local_rotation_deg"].get<double>(), 1.0, 1e-6);
  for (const auto& d : j["joints"]) {
    if (d["a"] == joint) {
      EXPECT_NEAR(d["max_local_rotation_deg"].get<double>(), 1.0, 1e-6);
    } else {
      EXPECT_LT(d["max_local_rotation_deg"].get<double>(), 1e-9) << d["a"];
    }
  }
  // Text output names the joint too, and a loose tolerance passes.
  const CliRun loose = RunMocap("diff " + ShellQuote(Seed()) + " " + ShellQuote(rotated) +
                                " --tolerance 100 --rotation-tolerance 1.5");
  EXPECT_EQ(loose.code, 0) << loose.out;
  EXPECT_NE(loose.out.find("worst joint: " + joint), std::string::npos) << loose.out;
}

TEST(CliDiff, MapFileAndMissingFiles) {
  MOCAP_REQUIRE_SHARED();
  TempDirGuard dir("diffmap");
  const auto map = dir.path / "map.json";
  mocap::Diagnostics diagnostics;
  ASSERT_TRUE(mocap::WriteFileBytes(map.string(), "{\"joint_map\": {\"Hips\": \"Hips\"}}", diagnostics));
  const CliRun run = RunMocap("diff " + ShellQuote(Seed()) + " " + ShellQuote(Seed()) + " --map " + ShellQuote(map));
  EXPECT_EQ(run.code, 0) << run.err;
  EXPECT_EQ(RunMocap("diff " + ShellQuote(Seed()) + " " + ShellQuote(dir.path / "missing.bvh")).code, 4);
  EXPECT_EQ(RunMocap("diff " + ShellQuote(Seed())).code, 2);
  ASSERT_TRUE(mocap::WriteFileBytes(map.string(), "[1, 2]", diagnostics));
  EXPECT_NE(RunMocap("diff " + ShellQuote(Seed()) + " " + ShellQuote(Seed()) + " --map " + ShellQuote(map)).code, 0);
}

}  // namespace
}  // namespace mocap::test
