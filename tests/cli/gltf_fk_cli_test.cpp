// SPDX-License-Identifier: MIT
// `mocap fk` on glTF files: the three.js oracles in shared/oracles/gltf through the CLI, and
// every hostile glTF class rejected with exit code 3 and its location.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "gltf_oracle_util.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// `mocap fk FILE --schema oracle --animation N --times ...` prints the oracle schema with the
// same values.
TEST(GltfOracle, CliFkMatchesOracle) {
  MOCAP_REQUIRE_SHARED();
  for (const fs::path& path : test::GltfOracleFiles()) {
    SCOPED_TRACE(path.string());
    const json oracle = json::parse(test::ReadText(path));
    std::string times;
    for (const json& t : oracle["times"]) times += (times.empty() ? "" : ",") + t.dump();
    std::string command = "'" + test::CliPath() + "' fk --schema oracle '" + (test::SharedData() / oracle["data"].get<std::string>()).string() + "'";
    if (!oracle["animation"].is_null()) command += " --animation " + std::to_string(oracle["animation_index"].get<int>());
    command += " --times " + times + " 2>/dev/null";
    std::string out;
    ASSERT_EQ(test::RunCommand(command, &out), 0) << command;
    const json ours = json::parse(out, nullptr, false);
    ASSERT_FALSE(ours.is_discarded()) << out.substr(0, 200);
    EXPECT_EQ(ours["nodes"], oracle["nodes"]);
    EXPECT_EQ(ours["node_in_scene"], oracle["node_in_scene"]);
    ASSERT_EQ(ours["world_positions"].size(), oracle["world_positions"].size());
    const double tol = test::IsSimpleSkin(oracle["data"].get<std::string>()) ? test::kSimpleSkinTol : test::kOraclePosTol;
    double worst = 0;
    for (size_t t = 0; t < oracle["world_positions"].size(); ++t) {
      for (size_t n = 0; n < oracle["world_positions"][t].size(); ++n) {
        worst = std::max(worst, (test::ToVec3(ours["world_positions"][t][n]) - test::ToVec3(oracle["world_positions"][t][n])).norm());
      }
    }
    EXPECT_LE(worst, tol);
  }
}

// Every hostile class of the glTF issue through the CLI: exit code 3 and the location (JSON
// pointer, or byte offset for GLB framing) in the message.
TEST(GltfOracle, CliFkRejectsHostileFilesWithExitCode3) {
  const auto dir = test::TempDir("gltf_cli_hostile");
  // 12 zero bytes: one float VEC3.
  const std::string buffer = R"("buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],)"
                             R"("bufferViews":[{"buffer":0,"byteLength":12}],)";
  const std::string mesh_node = R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)";
  struct Case {
    const char* name;
    std::string text;
    const char* location;
  };
  const std::vector<Case> cases = {
      {"accessor_out_of_range",
       R"({"asset":{"version":"2.0"},)" + buffer + mesh_node +
           R"("accessors":[{"bufferView":0,"componentType":5126,"count":100,"type":"VEC3"}],)"
           R"("nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})",
       "/accessors/0"},
      {"cyclic_nodes", R"({"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"children":[0]}],"scenes":[{"nodes":[]}]})",
       "/nodes/"},
      {"skin_joint_in_another_scene",
       R"({"asset":{"version":"2.0"},)" + buffer +
           R"("accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}],)"
           R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
           R"("nodes":[{"mesh":0,"skin":0},{"name":"joint"}],"skins":[{"joints":[1]}],)"
           R"("scenes":[{"nodes":[0]},{"nodes":[1]}]})",
       "/skins/0/joints/0"},
      {"skin_joints_without_common_root",
       R"({"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"name":"a"},{"name":"detached"}],)"
       R"("skins":[{"joints":[1,2]}],"scenes":[{"nodes":[0]}]})",
       "/skins/0/joints/1"},
      {"uri_escapes_folder", R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"../../etc/passwd"}]})",
       "/buffers/0/uri"},
      {"huge_declared_count",
       R"({"asset":{"version":"2.0"},)" + buffer + mesh_node +
           R"("accessors":[{"bufferView":0,"componentType":5126,"count":4294967295,"type":"VEC3"}],)"
           R"("nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})",
       "/accessors/0"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path path = dir / (std::string(c.name) + ".gltf");
    std::ofstream(path) << c.text;
    std::string out;
    EXPECT_EQ(test::RunCommand("'" + test::CliPath() + "' fk '" + path.string() + "' 2>&1", &out), 3) << out;
    EXPECT_NE(out.find(c.location), std::string::npos) << out;
  }
  // GLB framing: a header length that is not the file size, and a chunk longer than the file.
  const std::string json_chunk = R"({"asset":{"version":"2.0"}})";
  const auto glb = [&](uint32_t header_length, uint32_t chunk_length) {
    std::string b = "glTF";
    const auto u32 = [&](uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); };
    u32(2);
    u32(header_length);
    u32(chunk_length);
    b += "JSON";
    b += json_chunk;
    return b;
  };
  const uint32_t size = static_cast<uint32_t>(20 + json_chunk.size());
  const std::vector<std::tuple<std::string, std::string, std::string>> framing = {
      {"header_length", glb(size + 8, static_cast<uint32_t>(json_chunk.size())), "+0x8"},
      {"chunk_length", glb(size, 0x0fffffffu), "+0xc"}};
  for (const auto& [name, bytes, offset] : framing) {
    SCOPED_TRACE(name);
    const fs::path path = dir / (name + ".glb");
    std::ofstream(path, std::ios::binary) << bytes;
    std::string out;
    EXPECT_EQ(test::RunCommand("'" + test::CliPath() + "' fk '" + path.string() + "' 2>&1", &out), 3) << out;
    EXPECT_NE(out.find(offset), std::string::npos) << out;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mocap::formats
