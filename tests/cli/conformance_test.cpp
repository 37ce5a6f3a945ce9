// SPDX-License-Identifier: MIT
// `mocap fk` of every shared BVH against the Blender oracle in ../shared/oracles/bvh.
// Files are discovered, so BVH files added to the shared folder are checked too.
#include <gtest/gtest.h>

#include <cmath>

#include "cli_run.h"
#include "test_math.h"

namespace mocap::test {
namespace {

double Distance(const nlohmann::json& a, const nlohmann::json& b) {
  double sum = 0;
  for (size_t k = 0; k < 3; ++k) {
    const double d = a[k].get<double>() - b[k].get<double>();
    sum += d * d;
  }
  return std::sqrt(sum);
}

double LargestAbsCoordinate(const nlohmann::json& oracle) {
  double largest = 0;
  auto visit = [&](const nlohmann::json& frames) {
    for (const auto& frame : frames) {
      for (const auto& p : frame) {
        for (const auto& c : p) largest = std::max(largest, std::abs(c.get<double>()));
      }
    }
  };
  visit(oracle["positions"]);
  for (const auto& site : oracle["end_sites"]) {
    for (const auto& p : site["positions"]) {
      for (const auto& c : p) largest = std::max(largest, std::abs(c.get<double>()));
    }
  }
  return largest;
}

std::string JoinFrames(const nlohmann::json& frames) {
  std::string out;
  for (const auto& f : frames) out += (out.empty() ? "" : ",") + std::to_string(f.get<int64_t>());
  return out;
}

TEST(CliConformance, FkMatchesBlenderOracleForEverySharedBvh) {
  MOCAP_REQUIRE_SHARED();
  const std::filesystem::path data = SharedData();
  const auto files = FilesWithExtension(data / "bvh", ".bvh");
  ASSERT_FALSE(files.empty());
  for (const auto& file : files) {
    const std::filesystem::path rel = std::filesystem::relative(file, data);
    SCOPED_TRACE(rel.string());
    const std::filesystem::path oracle_path = SharedOracles() / (rel.string() + ".json");
    ASSERT_TRUE(std::filesystem::exists(oracle_path)) << "no oracle " << oracle_path;
    const nlohmann::json oracle = ParseJson(ReadText(oracle_path));
    ASSERT_FALSE(oracle.is_discarded());

    const CliRun run = RunMocap("fk " + ShellQuote(file) + " --schema oracle --frames " + JoinFrames(oracle["frames"]));
    ASSERT_EQ(run.code, 0) << run.err;
    const nlohmann::json fk = ParseJson(run.out);
    ASSERT_FALSE(fk.is_discarded());
    EXPECT_EQ(fk["frames"], oracle["frames"]);
    EXPECT_EQ(fk["frame_count"], oracle["frame_count"]);
    EXPECT_EQ(fk["frame_time"].get<double>(), oracle["frame_time"].get<double>());
    ASSERT_EQ(fk["joints"], oracle["joints"]);
    EXPECT_EQ(fk["parents"], oracle["parents"]);
    ASSERT_EQ(fk["positions"].size(), oracle["positions"].size());
    ASSERT_EQ(fk["end_sites"].size(), oracle["end_sites"].size());

    // Acceptance tolerance: max(1e-4, 2e-6 x skeleton extent); Blender evaluates in float32.
    const double tolerance = std::max(1e-4, 2e-6 * LargestAbsCoordinate(oracle));
    ErrorStats stats;
    for (size_t f = 0; f < oracle["positions"].size(); ++f) {
      for (size_t j = 0; j < oracle["joints"].size(); ++j) {
        stats.Add(Distance(fk["positions"][f][j], oracle["positions"][f][j]),
                  "row " + std::to_string(oracle["frames"][f].get<int64_t>()) + " joint " +
                      oracle["joints"][j].get<std::string>());
      }
      for (size_t e = 0; e < oracle["end_sites"].size(); ++e) {
        EXPECT_EQ(fk["end_sites"][e]["parent"], oracle["end_sites"][e]["parent"]);
        stats.Add(Distance(fk["end_sites"][e]["positions"][f], oracle["end_sites"][e]["positions"][f]),
                  "row " + std::to_string(oracle["frames"][f].get<int64_t>()) + " end site of " +
                      oracle["end_sites"][e]["parent"].get<std::string>());
      }
    }
    EXPECT_LE(stats.max, tolerance) << stats.Summary();

    // Without --frames, fk picks the oracle's frames by itself.
    const nlohmann::json defaults = ParseJson(RunMocap("fk " + ShellQuote(file) + " --schema oracle --no-end-sites").out);
    ASSERT_FALSE(defaults.is_discarded());
    EXPECT_EQ(defaults["frames"], oracle["frames"]);
  }
}

}  // namespace
}  // namespace mocap::test
