// SPDX-License-Identifier: MIT
// The glTF branch of `mocap fk --schema oracle`: node world transforms at arbitrary times
// (--times), evaluated with the glTF sampler semantics (no resampling), in the schema of
// shared/oracles/gltf.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "mocap/formats/gltf.h"

namespace mocap::cli {

int RunFkGltf(const std::string& file, const InputOptions& input, const std::string& times_text);
std::optional<std::vector<double>> ParseTimes(const std::string& text);  // cmd_fk.cpp

namespace {

using ojson = nlohmann::ordered_json;

ojson Triple(double x, double y, double z) { return ojson::array({x, y, z}); }

}  // namespace

int RunFkGltf(const std::string& file, const InputOptions& input, const std::string& times_text) {
  formats::GltfReadOptions options;
  options.strict = input.strict;
  options.limits = input.limits;
  const mocap::ParseResult<formats::GltfAsset> result = formats::ReadGltfFile(file, options);
  PrintDiagnostics(result.diagnostics);
  if (!result.ok()) return result.diagnostics.HasErrors() ? ExitCodeFor(result.diagnostics) : kExitBadInput;
  const formats::GltfAsset& asset = *result.value;
  const std::optional<int32_t> animation = formats::FindGltfAnimation(asset, input.animation);
  if (!animation) {
    return UsageError("fk", "--animation '" + input.animation + "' not found (" + std::to_string(asset.animations.size()) +
                                " animations)");
  }
  const double duration = *animation >= 0 ? asset.animations[static_cast<size_t>(*animation)].duration_s : 0.0;
  std::vector<double> times;
  if (!times_text.empty()) {
    const auto parsed = ParseTimes(times_text);
    if (!parsed) return UsageError("fk", "--times: expected comma-separated finite seconds, got '" + times_text + "'");
    times = *parsed;
  } else if (*animation < 0 || duration <= 0) {
    times = {0.0};
  } else {
    for (int i = 0; i < 12; ++i) times.push_back(duration * i / 11.0);
  }

  const std::vector<Mat4> world = formats::SampleNodeWorld(asset, *animation, times);
  const size_t n = asset.nodes.size();
  ojson out;
  out["data"] = file;
  if (*animation < 0) {
    out["animation"] = nullptr;
  } else if (asset.animations[static_cast<size_t>(*animation)].name.empty()) {
    out["animation"] = *animation;
  } else {
    out["animation"] = asset.animations[static_cast<size_t>(*animation)].name;
  }
  out["animation_index"] = *animation < 0 ? ojson(nullptr) : ojson(*animation);
  out["animation_count"] = asset.animations.size();
  out["duration"] = duration;
  out["times"] = times;
  ojson nodes = ojson::array(), in_scene = ojson::array(), parents = ojson::array();
  for (const auto& node : asset.nodes) {
    nodes.push_back(node.name.empty() ? ojson(nullptr) : ojson(node.name));
    in_scene.push_back(node.in_default_scene);
    parents.push_back(node.parent < 0 ? ojson(nullptr) : ojson(node.parent));
  }
  out["nodes"] = nodes;
  out["node_in_scene"] = in_scene;
  out["node_parents"] = parents;
  ojson positions = ojson::array(), rotations = ojson::array(), scales = ojson::array();
  for (size_t t = 0; t < times.size(); ++t) {
    ojson p = ojson::array(), r = ojson::array(), s = ojson::array();
    for (size_t i = 0; i < n; ++i) {
      const Mat4& m = world[t * n + i];
      p.push_back(Triple(m(0, 3), m(1, 3), m(2, 3)));
      const std::optional<Quat> q = formats::WorldRotation(m);
      r.push_back(q ? ojson::array({q->x(), q->y(), q->z(), q->w()}) : ojson(nullptr));
      const double sign = m.block<3, 3>(0, 0).determinant() < 0 ? -1.0 : 1.0;
      s.push_back(Triple(sign * m.col(0).head<3>().norm(), m.col(1).head<3>().norm(), m.col(2).head<3>().norm()));
    }
    positions.push_back(std::move(p));
    rotations.push_back(std::move(r));
    scales.push_back(std::move(s));
  }
  out["world_positions"] = std::move(positions);
  out["world_rotations"] = std::move(rotations);
  out["world_scales"] = std::move(scales);
  out["format"] = formats::FormatName(formats::FormatFromPath(file));
  const std::string text = JsonText(out);
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0) {
    std::fprintf(stderr, "mocap fk: error: cannot write to stdout\n");
    return kExitIo;
  }
  return kExitOk;
}

}  // namespace mocap::cli
