// SPDX-License-Identifier: MIT
// mocap info FILE [--json]: what a motion file holds (joints, hierarchy with channels, end
// sites, frames, frame time and rate, duration, units).
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"

namespace mocap::cli {
namespace {

using InfoArgs = FileReportArgs;

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) {
    if (!out.empty()) out += ' ';
    out += s;
  }
  return out;
}

const std::vector<std::string>& ChannelsOf(const formats::SourceInfo& source, int32_t joint) {
  static const std::vector<std::string> kNone;
  return static_cast<size_t>(joint) < source.channels.size() ? source.channels[static_cast<size_t>(joint)] : kNone;
}

std::string FrameTimeText(const formats::LoadedMotion& loaded) {
  return loaded.source.frame_time_text.empty() ? FormatDouble(loaded.motion.clip.frame_time_s)
                                                : loaded.source.frame_time_text;
}

void PrintTree(const formats::LoadedMotion& loaded, int32_t joint, int depth, std::string& out) {
  const Skeleton& skeleton = loaded.motion.skeleton;
  const std::string indent(static_cast<size_t>(2 * depth + 2), ' ');
  const std::vector<std::string>& channels = ChannelsOf(loaded.source, joint);
  out += indent + skeleton.names[static_cast<size_t>(joint)];
  if (!channels.empty()) out += "  [" + Join(channels) + "]";
  out += '\n';
  for (const EndSite& site : skeleton.end_sites) {
    if (site.parent != joint) continue;
    out += indent + "  End Site";
    if (!site.name.empty()) out += " " + site.name;
    out += '\n';
  }
  for (int32_t child : skeleton.Children(joint)) PrintTree(loaded, child, depth + 1, out);
}

nlohmann::ordered_json InfoJson(const std::string& path, const formats::LoadedMotion& loaded) {
  const Skeleton& skeleton = loaded.motion.skeleton;
  const Clip& clip = loaded.motion.clip;
  nlohmann::ordered_json j;
  j["file"] = path;
  j["format"] = formats::FormatName(loaded.source.format);
  j["joint_count"] = skeleton.joint_count();
  nlohmann::ordered_json joints = nlohmann::ordered_json::array();
  for (int32_t i = 0; i < skeleton.joint_count(); ++i) {
    const size_t u = static_cast<size_t>(i);
    const int32_t parent = skeleton.parents[u];
    const Vec3& t = skeleton.rest_local[u].translation;
    nlohmann::ordered_json joint;
    joint["name"] = skeleton.names[u];
    joint["parent"] = parent < 0 ? nlohmann::ordered_json(nullptr)
                                 : nlohmann::ordered_json(skeleton.names[static_cast<size_t>(parent)]);
    joint["depth"] = skeleton.Depth(i);
    joint["channels"] = ChannelsOf(loaded.source, i);
    joint["rest_translation"] = {t.x(), t.y(), t.z()};
    joint["translation_animated"] =
        u < clip.translation_animated.size() && clip.translation_animated[u] != 0;
    joints.push_back(std::move(joint));
  }
  j["joints"] = std::move(joints);
  j["end_site_count"] = skeleton.end_sites.size();
  nlohmann::ordered_json sites = nlohmann::ordered_json::array();
  for (const EndSite& site : skeleton.end_sites) {
    nlohmann::ordered_json s;
    s["parent"] = skeleton.names[static_cast<size_t>(site.parent)];
    if (!site.name.empty()) s["name"] = site.name;
    s["offset"] = {site.offset.x(), site.offset.y(), site.offset.z()};
    sites.push_back(std::move(s));
  }
  j["end_sites"] = std::move(sites);
  j["frame_count"] = loaded.file_frame_count();
  j["declared_frame_count"] = loaded.source.declared_frames >= 0 ? nlohmann::ordered_json(loaded.source.declared_frames)
                                                                  : nlohmann::ordered_json(nullptr);
  j["frame_time"] = clip.frame_time_s;
  j["frame_time_text"] = FrameTimeText(loaded);
  j["rate"] = clip.rate.ToString();
  j["fps"] = clip.rate.fps();
  j["duration_s"] = loaded.file_duration_s();
  const std::string units = UnitsOf(loaded);
  j["units"] = units.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(units);
  const CoordinateSystem& coords = skeleton.coords;
  j["meters_per_unit"] = coords.unit_known() ? nlohmann::ordered_json(coords.meters_per_unit) : nlohmann::ordered_json(nullptr);
  j["unit"] = UnitJson(coords);
  j["axes"] = AxesJson(coords);
  j["rest_height"] = RestHeight(loaded.motion);
  j["rest_height_m"] = coords.unit_known() ? nlohmann::ordered_json(RestHeight(loaded.motion) * coords.meters_per_unit)
                                           : nlohmann::ordered_json(nullptr);
  if (!loaded.source.animations.empty()) j["animations"] = loaded.source.animations;
  if (!clip.name.empty()) j["clip_name"] = clip.name;
  return j;
}

std::string InfoText(const std::string& path, const formats::LoadedMotion& loaded) {
  const Skeleton& skeleton = loaded.motion.skeleton;
  const Clip& clip = loaded.motion.clip;
  std::string out;
  auto line = [&](const char* key, const std::string& value) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%-12s", key);
    out += buf + value + '\n';
  };
  line("file:", path);
  line("format:", formats::FormatName(loaded.source.format));
  line("joints:", std::to_string(skeleton.joint_count()));
  line("end sites:", std::to_string(skeleton.end_sites.size()));
  std::string frames = std::to_string(loaded.file_frame_count());
  if (loaded.source.declared_frames >= 0) {
    frames += loaded.source.declared_frames == loaded.file_frame_count()
                  ? " (declared " + std::to_string(loaded.source.declared_frames) + ")"
                  : " (declared " + std::to_string(loaded.source.declared_frames) + ": all rows present are used)";
  }
  line("frames:", frames);
  line("frame time:", FrameTimeText(loaded) + " s");
  line("rate:", clip.rate.ToString() + " fps");
  line("duration:", FormatDouble(loaded.file_duration_s()) + " s");
  const CoordinateSystem& coords = skeleton.coords;
  const std::string declared = loaded.source.units;
  line("unit:", DescribeUnit(coords) + (declared.empty() ? "" : "; file: " + declared));
  line("axes:", DescribeAxes(coords));
  const double height = RestHeight(loaded.motion);
  char height_text[96];
  std::snprintf(height_text, sizeof height_text, "%.6g units (rest pose, along the up axis)", height);
  std::string height_line = height_text;
  if (coords.unit_known()) {
    std::snprintf(height_text, sizeof height_text, " = %.4g m", height * coords.meters_per_unit);
    height_line += height_text;
  }
  line("height:", height_line);
  if (!loaded.source.animations.empty()) line("animations:", Join(loaded.source.animations));
  out += "hierarchy:\n";
  for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
    if (skeleton.parents[static_cast<size_t>(j)] < 0) PrintTree(loaded, j, 0, out);
  }
  return out;
}

int RunInfo(const InfoArgs& args) {
  int exit_code = kExitOk;
  // The hierarchy and the timing need no frame; --units auto looks at the first.
  const std::optional<formats::LoadedMotion> loaded =
      LoadForCommand(args.file, args.input, exit_code, formats::ClipFrames::kFirst);
  if (!loaded) return exit_code;
  const std::string text = args.json ? JsonText(InfoJson(args.file, *loaded), 2) : InfoText(args.file, *loaded);
  std::fputs(text.c_str(), stdout);
  return kExitOk;
}

void SetupInfo(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<InfoArgs>(app, "info",
      "Print joints, hierarchy, channels, frames, rate, duration and units", exit_code, RunInfo);
  args->Register(*cmd, "Motion file (.bvh, .amc, .asf, .gltf, .glb, ...)", "Print JSON instead of text");
}

MOCAP_REGISTER_COMMAND(10, SetupInfo);

}  // namespace
}  // namespace mocap::cli
