// SPDX-License-Identifier: MIT
// `mocap skin GLTF --times ...` against the three.js `skinned` oracles in shared/oracles/gltf.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>

#include "mocap/formats/vertex_cache.h"
#include "test_data.h"

namespace mocap {
namespace {

TEST(SkinGltfOracle, SkinnedPositionsMatchThreeJs) {
  MOCAP_REQUIRE_SHARED();
  size_t checked = 0;
  const auto dir = test::TempDir("skin_gltf_oracle");
  for (const auto& oracle : test::FilesWithExtension(test::SharedOracles() / "gltf", ".json")) {
    const auto j = nlohmann::json::parse(test::ReadText(oracle), nullptr, false);
    if (j.is_discarded() || !j.contains("skinned") || !j["skinned"].is_array() || j["skinned"].empty()) continue;
    // Oracle file name = data file name + ".json", in the same relative folder.
    const auto rel = std::filesystem::relative(oracle, test::SharedOracles() / "gltf");
    auto data = test::SharedData() / "gltf" / rel;
    data.replace_extension();
    if (!std::filesystem::exists(data)) continue;
    std::ostringstream times;
    times.precision(17);  // the oracle times exactly (6 digits would move fast joints by ~1e-4)
    for (size_t i = 0; i < j["times"].size(); ++i) times << (i ? "," : "") << j["times"][i].get<double>();
    const std::string out = (dir / "o.pc2").string();
    std::string log;
    const int rc = test::RunCommand(test::CliPath() + " skin '" + data.string() + "' -o '" + out + "' --times " +
                                        times.str() + " 2>&1", &log);
    ASSERT_EQ(rc, 0) << data << ": " << log;
    auto cache = formats::ReadPc2(out, {});
    ASSERT_TRUE(cache.ok()) << cache.diagnostics.FormatAll();
    ASSERT_EQ(cache.value->frame_count(), j["times"].size());
    const bool simple_skin = data.filename().string().find("SimpleSkin") != std::string::npos;
    const double tol = simple_skin ? 1e-3 : 1e-4;  // SimpleSkin's oracle is coarser (issue text)
    size_t base = 0;
    double worst = 0;
    for (const auto& prim : j["skinned"]) {
      for (size_t t = 0; t < j["times"].size(); ++t) {
        const auto frame = cache.value->Frame(t);
        const auto& verts = prim["vertices"];
        for (size_t k = 0; k < verts.size(); ++k) {
          const size_t v = base + verts[k].get<size_t>();
          ASSERT_LT(v, cache.value->vertex_count);
          for (size_t c = 0; c < 3; ++c) {
            worst = std::max(worst, std::abs(prim["positions"][t][k][c].get<double>() - frame[3 * v + c]));
          }
        }
      }
      base += prim["vertex_count"].get<size_t>();
    }
    EXPECT_LT(worst, tol) << data;
    std::printf("%s: max |skinned - three.js| = %.3g\n", data.filename().c_str(), worst);
    ++checked;
  }
  EXPECT_GT(checked, 0u);
}

}  // namespace
}  // namespace mocap
