// SPDX-License-Identifier: MIT
// mocap fk IN [--frames all|i,j,k|A:B] [--end-sites|--no-end-sites]: world positions of joint
// origins and end sites as JSON on stdout, in the schema of the oracles in ../shared/oracles.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"
#include "mocap/skeleton/local_to_model_job.h"

namespace mocap::cli {

// glTF/GLB: node world transforms at arbitrary --times (cmd_fk_gltf.cpp).
int RunFkGltf(const std::string& file, const InputOptions& input, const std::string& times_text);

namespace {

struct FkArgs {
  std::string file;
  std::string frames;
  std::string times;
  bool end_sites = true;
  InputOptions input;
};

nlohmann::ordered_json Point(const Vec3& p) { return nlohmann::ordered_json::array({p.x(), p.y(), p.z()}); }

int RunFk(const FkArgs& args) {
  const formats::FileFormat format = formats::FormatFromPath(args.file);
  if (format == formats::FileFormat::kGltf || format == formats::FileFormat::kGlb) {
    if (!args.frames.empty()) return UsageError("fk", "--frames does not apply to glTF; use --times");
    return RunFkGltf(args.file, args.input, args.times);
  }
  if (!args.times.empty()) return UsageError("fk", "--times applies to glTF input only; use --frames");
  int exit_code = kExitOk;
  const std::optional<formats::LoadedMotion> loaded = LoadForCommand(args.file, args.input, exit_code);
  if (!loaded) return exit_code;
  const Skeleton& skeleton = loaded->motion.skeleton;
  const Clip& clip = loaded->motion.clip;

  // frame_count follows the oracle schema: the count the file declares when it declares one
  // (BVH "Frames:"), else the frames read. Every row read can still be asked for explicitly.
  const int64_t declared = loaded->source.declared_frames;
  const int64_t frame_count = declared >= 0 ? declared : clip.frame_count;
  std::vector<int64_t> frames;
  if (args.frames.empty()) {
    frames = DefaultFkFrames(std::min(frame_count, clip.frame_count));
  } else {
    std::string error;
    const std::optional<FrameSelection> selection = ParseFrameSelection(args.frames, clip.frame_count, error);
    if (!selection) return UsageError("fk", "--frames: " + error);
    frames = selection->frames;
  }

  nlohmann::ordered_json out;
  out["data"] = args.file;
  out["frame_count"] = frame_count;
  out["frame_time"] = clip.frame_time_s;
  out["frames"] = frames;
  nlohmann::ordered_json joints = nlohmann::ordered_json::array(), parents = nlohmann::ordered_json::array();
  for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
    joints.push_back(skeleton.names[static_cast<size_t>(j)]);
    const int32_t p = skeleton.parents[static_cast<size_t>(j)];
    parents.push_back(p < 0 ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(skeleton.names[static_cast<size_t>(p)]));
  }
  out["joints"] = std::move(joints);
  out["parents"] = std::move(parents);

  nlohmann::ordered_json positions = nlohmann::ordered_json::array();
  std::vector<nlohmann::ordered_json> site_positions(skeleton.end_sites.size(), nlohmann::ordered_json::array());
  std::vector<Vec3> joint_points, site_points;
  ProgressBar progress("fk", static_cast<int64_t>(frames.size()));
  for (size_t i = 0; i < frames.size(); ++i) {
    FramePositions(skeleton, clip, frames[i], joint_points, site_points);
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (const Vec3& p : joint_points) row.push_back(Point(p));
    positions.push_back(std::move(row));
    for (size_t e = 0; e < site_points.size(); ++e) site_positions[e].push_back(Point(site_points[e]));
    progress.Update(static_cast<int64_t>(i + 1));
  }
  progress.Finish();
  out["positions"] = std::move(positions);
  if (args.end_sites) {
    nlohmann::ordered_json sites = nlohmann::ordered_json::array();
    for (size_t e = 0; e < skeleton.end_sites.size(); ++e) {
      nlohmann::ordered_json site;
      site["parent"] = skeleton.names[static_cast<size_t>(skeleton.end_sites[e].parent)];
      if (!skeleton.end_sites[e].name.empty()) site["name"] = skeleton.end_sites[e].name;
      site["positions"] = std::move(site_positions[e]);
      sites.push_back(std::move(site));
    }
    out["end_sites"] = std::move(sites);
  }
  // Extras beyond the oracle schema.
  out["format"] = formats::FormatName(loaded->source.format);
  out["loaded_frame_count"] = clip.frame_count;
  const std::string units = UnitsOf(*loaded);
  out["units"] = units.empty() ? nlohmann::ordered_json("as written in the file") : nlohmann::ordered_json(units);

  const std::string text = JsonText(out);
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0) {
    std::fprintf(stderr, "mocap fk: error: cannot write to stdout\n");
    return kExitIo;
  }
  return kExitOk;
}

void SetupFk(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<FkArgs>(app, "fk",
      "World positions of joints and end sites as JSON (oracle schema)", exit_code, RunFk);
  cmd->add_option("IN", args->file, "Motion file")->required();
  cmd->add_option("--frames", args->frames,
                  "all | i,j,k | A:B (0-based, inclusive); default: all frames when there are at most 12, "
                  "else the 12 frames round(i*(n-1)/11)");
  cmd->add_option("--times", args->times,
                  "glTF only: comma-separated times in seconds (default: 12 times over the animation)");
  cmd->add_flag("--end-sites,!--no-end-sites", args->end_sites,
                "Include end-site positions (default; --no-end-sites leaves them out)");
  args->input.Register(*cmd);
}

MOCAP_REGISTER_COMMAND(30, SetupFk);

}  // namespace
}  // namespace mocap::cli
