// SPDX-License-Identifier: MIT
// Rewritten shared files against the independent oracles of their sources (shared/oracles):
// what `mocap convert` writes must still hold the positions that AMCParser (ASF/AMC) and
// Blender (BVH) computed from the original. ASF/AMC has no reader but ours, so this is the
// independent check its outputs can get; for BVH it adds the oracle to Assimp's reading
// (assimp_readback_test).
#include <gtest/gtest.h>

#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string FramesOf(const json& oracle) {
  std::string out;
  for (const auto& f : oracle["frames"]) out += (out.empty() ? "" : ",") + std::to_string(f.get<int64_t>());
  return out;
}

// The oracle's positions as `fk` (oracle schema) gives them: joint origins, or for ASF/AMC
// (`bone_ends`) the end point of every bone, as AMCParser reports bones: the root's origin; for
// a bone, the origin of its first child, or its End Site for a leaf.
std::vector<Vec3> OraclePoints(const json& fk, size_t k, bool bone_ends) {
  std::vector<Vec3> out;
  const json& names = fk["joints"];
  for (size_t j = 0; j < names.size(); ++j) {
    if (!bone_ends || fk["parents"][j].is_null()) {
      out.push_back(JsonVec3(fk["positions"][k][j]));
      continue;
    }
    size_t child = j + 1;
    while (child < names.size() && fk["parents"][child] != names[j]) ++child;
    if (child < names.size()) {
      out.push_back(JsonVec3(fk["positions"][k][child]));
      continue;
    }
    for (const json& site : fk["end_sites"]) {
      if (site["parent"] == names[j]) {
        out.push_back(JsonVec3(site["positions"][k]));
        break;
      }
    }
    if (out.size() != j + 1) out.push_back(Vec3::Constant(NAN));  // no end: fails the comparison
  }
  return out;
}

// `mocap fk ARGS --schema oracle` at the oracle's frames: the oracle's joints and parents, and
// every position (joints, or bone ends, and End Sites where the oracle lists them) within
// `tolerance`.
void ExpectOraclePositions(const std::string& fk_args, const json& oracle, bool bone_ends, double tolerance) {
  const CliRun run = RunMocap("fk " + fk_args + " --schema oracle --frames " + FramesOf(oracle));
  ASSERT_EQ(run.code, 0) << run.err;
  const json fk = ParseJson(run.out);
  ASSERT_FALSE(fk.is_discarded());
  ASSERT_EQ(fk["joints"], oracle["joints"]);
  EXPECT_EQ(fk["parents"], oracle["parents"]);
  ASSERT_EQ(fk["positions"].size(), oracle["positions"].size());
  const size_t sites = oracle.contains("end_sites") ? oracle["end_sites"].size() : 0;
  if (sites) {
    ASSERT_EQ(fk["end_sites"].size(), sites);
  }
  ErrorStats err;
  for (size_t k = 0; k < oracle["positions"].size(); ++k) {
    const std::string at = " frame " + std::to_string(oracle["frames"][k].get<int64_t>());
    const std::vector<Vec3> points = OraclePoints(fk, k, bone_ends);
    for (size_t j = 0; j < points.size(); ++j) {
      err.Add((points[j] - JsonVec3(oracle["positions"][k][j])).norm(), oracle["joints"][j].get<std::string>() + at);
    }
    for (size_t e = 0; e < sites; ++e) {
      err.Add((JsonVec3(fk["end_sites"][e]["positions"][k]) - JsonVec3(oracle["end_sites"][e]["positions"][k])).norm(),
              "End Site of " + oracle["end_sites"][e]["parent"].get<std::string>() + at);
    }
  }
  std::printf("[readback] %s vs oracle: max %.3g at %s\n", fk_args.c_str(), err.max, err.max_at.c_str());
  EXPECT_LE(err.max, tolerance) << err.Summary();
}

// CMU 01_01 (2751 frames) rewritten as it is and re-expressed in XYZ order, against AMCParser.
TEST(OracleReadback, RewrittenAmcHoldsTheAmcParserPositions) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard dir("readback_oracle_amc");
  const fs::path cmu = SharedData() / "asf_amc" / "cmu";
  const json oracle = ParseJson(ReadText(SharedOracles() / "asf_amc" / "cmu" / "01_01.amc.json"));
  ASSERT_FALSE(oracle.is_discarded());
  for (const auto& [name, options] :
       std::vector<std::pair<std::string, std::string>>{{"same.amc", ""}, {"xyz.amc", " --rotation-order XYZ"}}) {
    SCOPED_TRACE(name);
    const CliRun run = RunMocap("convert " + ShellQuote(cmu / "01_01.amc") + " " + ShellQuote(dir.path / name) +
                                " --skeleton " + ShellQuote(cmu / "01.asf") + options);
    ASSERT_EQ(run.code, 0) << run.err;
    // The oracles are float64, as our reader: 1e-6 units (tests/formats/asf_oracle_test.cpp).
    ExpectOraclePositions(
        ShellQuote(dir.path / name) + " --skeleton " + ShellQuote(fs::path(dir.path / name).replace_extension(".asf")),
        oracle, true, 1e-6);
  }
}

// Two shared BVH files rewritten in XYZ order and through .glb back to BVH, against Blender.
TEST(OracleReadback, RewrittenBvhHoldsBlendersPositions) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard dir("readback_oracle_bvh");
  for (const char* rel : {"bvh/bandai_namco/dataset-2_wave-left-hand_active_011.bvh", "bvh/makehuman/walk1.bvh"}) {
    SCOPED_TRACE(rel);
    const json oracle = ParseJson(ReadText(SharedOracles() / (std::string(rel) + ".json")));
    ASSERT_FALSE(oracle.is_discarded());
    const fs::path src = SharedData() / rel;
    ASSERT_EQ(
        RunMocap("convert " + ShellQuote(src) + " " + ShellQuote(dir.path / "xyz.bvh") + " --rotation-order XYZ").code,
        0);
    ASSERT_EQ(RunMocap("convert " + ShellQuote(src) + " " + ShellQuote(dir.path / "w.glb")).code, 0);
    ASSERT_EQ(RunMocap("convert " + ShellQuote(dir.path / "w.glb") + " " + ShellQuote(dir.path / "back.bvh")).code, 0);
    double largest = 0;
    for (const auto& frame : oracle["positions"]) {
      for (const auto& p : frame) largest = std::max(largest, JsonVec3(p).lpNorm<Eigen::Infinity>());
    }
    // The conformance bar (Blender evaluates in float32): max(1e-4, 2e-6 x the largest coordinate).
    const double tolerance = std::max(1e-4, 2e-6 * largest);
    ExpectOraclePositions(ShellQuote(dir.path / "xyz.bvh"), oracle, false, tolerance);
    ExpectOraclePositions(ShellQuote(dir.path / "back.bvh"), oracle, false, tolerance);
  }
}

}  // namespace
}  // namespace mocap::test
