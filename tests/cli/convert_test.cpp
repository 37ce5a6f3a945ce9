// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "cli_run.h"
#include "mocap/base/sha256.h"
#include "mocap/formats/bvh.h"
#include "mocap/skeleton/euler.h"
#include "test_math.h"

namespace mocap::test {
namespace {

formats::BvhDocument ParseFile(const std::filesystem::path& path) {
  const std::string text = ReadText(path);
  mocap::ParseResult<formats::BvhDocument> parsed = formats::ParseBvh(text, path.string(), {});
  EXPECT_TRUE(parsed.value.has_value()) << path << "\n" << parsed.diagnostics.FormatAll();
  return parsed.value ? std::move(*parsed.value) : formats::BvhDocument{};
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Hierarchy, names, channel orders, End Sites and Frame Time text equal; motion rows
// [first, first + count) of `source` equal `copy` bit for bit.
void ExpectValueExact(const formats::BvhDocument& source, const formats::BvhDocument& copy, int64_t first,
                      int64_t count, const std::string& what) {
  ASSERT_EQ(source.joints.size(), copy.joints.size()) << what;
  for (size_t j = 0; j < source.joints.size(); ++j) {
    const auto& a = source.joints[j];
    const auto& b = copy.joints[j];
    EXPECT_EQ(a.name, b.name) << what;
    EXPECT_EQ(a.parent, b.parent) << what << " joint " << a.name;
    EXPECT_EQ(a.channels, b.channels) << what << " joint " << a.name;
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(SameBits(a.offset[k], b.offset[k])) << what << " offset of " << a.name;
    ASSERT_EQ(a.end_sites.size(), b.end_sites.size()) << what << " joint " << a.name;
    for (size_t e = 0; e < a.end_sites.size(); ++e) {
      for (int k = 0; k < 3; ++k) EXPECT_TRUE(SameBits(a.end_sites[e].offset[k], b.end_sites[e].offset[k])) << what;
    }
  }
  EXPECT_EQ(source.frame_time_text, copy.frame_time_text) << what;
  ASSERT_EQ(copy.frame_count, count) << what;
  EXPECT_EQ(copy.declared_frames, count) << what;
  ASSERT_EQ(source.channel_count, copy.channel_count) << what;
  const size_t cc = source.channel_count;
  size_t mismatches = 0;
  for (size_t i = 0; i < static_cast<size_t>(count) * cc; ++i) {
    if (!SameBits(source.motion[static_cast<size_t>(first) * cc + i], copy.motion[i])) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0u) << what;
}

// `mocap convert IN OUT OPTIONS`.
CliRun Convert(const std::filesystem::path& in, const std::filesystem::path& out, const std::string& options = "") {
  return RunMocap("convert " + ShellQuote(in) + " " + ShellQuote(out) + options);
}

// Converts the two-joint fixture into `dir` / `name` with `options`; the run must succeed.
void ConvertFixture(const TempDirGuard& dir, const std::string& name, const std::string& options,
                    std::filesystem::path& out) {
  out = dir.path / name;
  const CliRun run = Convert(CliData("two_joints_hand_computed.bvh"), out, options);
  ASSERT_EQ(run.code, 0) << run.err;
}

// glTF output names its source and the SHA-256 of the bytes the reader read, for every input
// format that reads its own bytes.
TEST(CliConvert, GltfOutputRecordsTheSourceHash) {
  const TempDirGuard dir("convert_provenance");
  const auto src = CliData("two_joints_hand_computed.bvh");
  std::filesystem::path out;
  ASSERT_NO_FATAL_FAILURE(ConvertFixture(dir, "out.gltf", "", out));
  const nlohmann::json doc = nlohmann::json::parse(test::ReadText(out));
  const nlohmann::json& extras = doc["asset"]["extras"]["mocapkit"];
  EXPECT_EQ(extras["source"], "two_joints_hand_computed.bvh");
  EXPECT_EQ(extras["source_sha256"], Sha256Hex(test::ReadText(src)));
  // And from a glTF source (its JSON file; the buffers it names are not part of the hash).
  const auto again = dir.path / "again.glb";
  const CliRun rerun = Convert(out, again);
  ASSERT_EQ(rerun.code, 0) << rerun.err;
  const std::string glb = test::ReadText(again);
  ASSERT_GT(glb.size(), 20u);
  const uint32_t json_length = static_cast<uint8_t>(glb[12]) | static_cast<uint8_t>(glb[13]) << 8 |
                               static_cast<uint8_t>(glb[14]) << 16 | static_cast<uint32_t>(static_cast<uint8_t>(glb[15])) << 24;
  const nlohmann::json glb_doc = nlohmann::json::parse(glb.substr(20, json_length));
  EXPECT_EQ(glb_doc["asset"]["extras"]["mocapkit"]["source_sha256"], Sha256Hex(test::ReadText(out)));
}

TEST(CliConvert, BvhToBvhIsValueExact) {
  const TempDirGuard dir("convert_exact");
  const auto src = CliData("two_joints_hand_computed.bvh");
  std::filesystem::path out;
  ASSERT_NO_FATAL_FAILURE(ConvertFixture(dir, "copy.bvh", "", out));
  const formats::BvhDocument a = ParseFile(src), b = ParseFile(out);
  ExpectValueExact(a, b, 0, a.frame_count, "two_joints");
}

TEST(CliConvert, FramesRangeIsInclusiveAndValueExact) {
  const TempDirGuard dir("convert_frames");
  const auto src = CliData("two_joints_hand_computed.bvh");
  std::filesystem::path out;
  ASSERT_NO_FATAL_FAILURE(ConvertFixture(dir, "rows_1_2.bvh", " --frames 1:2", out));
  ExpectValueExact(ParseFile(src), ParseFile(out), 1, 2, "--frames 1:2");

  const auto tail = dir.path / "tail.bvh";
  ASSERT_EQ(Convert(src, tail, " --frames 3:").code, 0);
  ExpectValueExact(ParseFile(src), ParseFile(tail), 3, 1, "--frames 3:");
}

TEST(CliConvert, FramesRangeWorksThroughTheCanonicalPath) {
  const TempDirGuard dir("convert_frames_reorder");
  const auto src = CliData("two_joints_hand_computed.bvh");
  const auto out = dir.path / "rows.bvh";
  ASSERT_EQ(Convert(src, out, " --frames 1:3 --rotation-order XYZ").code,
            0);
  const nlohmann::json a = ParseJson(RunMocap("fk " + ShellQuote(src) + " --frames 1:3").out);
  const nlohmann::json b = ParseJson(RunMocap("fk " + ShellQuote(out) + " --frames all").out);
  ASSERT_EQ(b["frames"].size(), 3u);
  for (size_t f = 0; f < 3; ++f) {
    for (size_t j = 0; j < 2; ++j) {
      for (size_t k = 0; k < 3; ++k) {
        EXPECT_NEAR(a["positions"][f][j][k].get<double>(), b["positions"][f][j][k].get<double>(), 1e-9);
      }
    }
  }
}

TEST(CliConvert, RotationOrderRewritesChannelsAndKeepsFk) {
  const TempDirGuard dir("convert_order");
  const auto src = dir.path / "walk.bvh";
  ASSERT_EQ(RunMocap("demo " + ShellQuote(src)).code, 0);
  const nlohmann::json reference = ParseJson(RunMocap("fk " + ShellQuote(src) + " --frames all").out);
  ASSERT_FALSE(reference.is_discarded());
  double extent = 0;
  for (const auto& frame : reference["positions"]) {
    for (const auto& p : frame) {
      for (const auto& c : p) extent = std::max(extent, std::abs(c.get<double>()));
    }
  }
  for (const char* order : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "auto"}) {
    SCOPED_TRACE(order);
    const auto out = dir.path / (std::string("walk_") + order + ".bvh");
    const CliRun run = Convert(src, out, std::string(" --rotation-order ") + order);
    ASSERT_EQ(run.code, 0) << run.err;
    const formats::BvhDocument doc = ParseFile(out);
    if (std::string(order) != "auto") {
      // Application order XYZ = Rz*Ry*Rx is written "Zrotation Yrotation Xrotation".
      const std::array<int, 3> axes = EulerAxes(*ParseEulerOrder(order));
      for (const auto& joint : doc.joints) {
        std::vector<formats::BvhChannel> rotations;
        for (formats::BvhChannel c : joint.channels) {
          if (c >= formats::BvhChannel::kXrotation) rotations.push_back(c);
        }
        ASSERT_EQ(rotations.size(), 3u) << joint.name;
        for (int k = 0; k < 3; ++k) {
          EXPECT_EQ(static_cast<int>(rotations[static_cast<size_t>(k)]) - static_cast<int>(formats::BvhChannel::kXrotation),
                    axes[static_cast<size_t>(2 - k)])
              << joint.name;
        }
      }
    }
    const nlohmann::json fk = ParseJson(RunMocap("fk " + ShellQuote(out) + " --frames all").out);
    ASSERT_FALSE(fk.is_discarded());
    ASSERT_EQ(fk["positions"].size(), reference["positions"].size());
    ErrorStats stats;
    for (size_t f = 0; f < fk["positions"].size(); ++f) {
      for (size_t j = 0; j < fk["positions"][f].size(); ++j) {
        for (size_t k = 0; k < 3; ++k) {
          stats.Add(std::abs(fk["positions"][f][j][k].get<double>() - reference["positions"][f][j][k].get<double>()));
        }
      }
    }
    EXPECT_LE(stats.max, kExactRel * extent) << stats.Summary();
  }
}

TEST(CliConvert, StrictFailsOnFrameCountMismatch) {
  const TempDirGuard dir("convert_strict");
  const auto src = CliData("frames_header_too_small.bvh");
  const auto out = dir.path / "out.bvh";
  const CliRun lenient = Convert(src, out);
  EXPECT_EQ(lenient.code, 0) << lenient.err;
  EXPECT_NE(lenient.err.find("warning[BVH006]"), std::string::npos) << lenient.err;
  // Every row present wins: the output declares and holds 3 frames.
  EXPECT_EQ(ParseFile(out).frame_count, 3);
  std::filesystem::remove(out);
  const CliRun strict = RunMocap("convert --strict " + ShellQuote(src) + " " + ShellQuote(out));
  EXPECT_EQ(strict.code, 3);
  EXPECT_NE(strict.err.find("error[BVH006]"), std::string::npos) << strict.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliConvert, StrictAcceptsLosslessConversion) {
  const TempDirGuard dir("convert_strict_ok");
  const auto out = dir.path / "out.bvh";
  EXPECT_EQ(RunMocap("convert --strict " + ShellQuote(CliData("two_joints_hand_computed.bvh")) + " " + ShellQuote(out) +
                     " --rotation-order ZYX")
                .code,
            0);
  EXPECT_TRUE(std::filesystem::exists(out));
}

TEST(CliConvert, StrictRefusesLossyConversion) {
  MOCAP_REQUIRE_SHARED();
  // RiggedSimple animates scale, which BVH cannot store.
  const auto src = SharedData() / "gltf" / "RiggedSimple" / "RiggedSimple.glb";
  const TempDirGuard dir("convert_lossy");
  const auto out = dir.path / "out.bvh";
  const CliRun lenient = Convert(src, out);
  ASSERT_EQ(lenient.code, 0) << lenient.err;
  EXPECT_NE(lenient.err.find("warning[GEN004]"), std::string::npos) << lenient.err;
  std::filesystem::remove(out);
  const CliRun strict = RunMocap("convert --strict " + ShellQuote(src) + " " + ShellQuote(out));
  EXPECT_EQ(strict.code, 1) << strict.err;
  EXPECT_NE(strict.err.find("error[GEN004]"), std::string::npos) << strict.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliConvert, EverySharedBvhRoundTripsValueExactAndIdempotent) {
  MOCAP_REQUIRE_SHARED();
  const auto files = FilesWithExtension(SharedData() / "bvh", ".bvh");
  ASSERT_FALSE(files.empty());
  const TempDirGuard dir("convert_shared");
  for (const auto& src : files) {
    SCOPED_TRACE(src.string());
    const auto once = dir.path / "once.bvh";
    const auto twice = dir.path / "twice.bvh";
    const CliRun run = Convert(src, once);
    ASSERT_EQ(run.code, 0) << run.err;
    ASSERT_EQ(Convert(once, twice).code, 0);
    const formats::BvhDocument source = ParseFile(src);
    ExpectValueExact(source, ParseFile(once), 0, source.frame_count, src.filename().string());
    EXPECT_EQ(ReadText(once), ReadText(twice)) << "writing is not idempotent";
  }
}

}  // namespace
}  // namespace mocap::test
