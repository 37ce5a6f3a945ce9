// SPDX-License-Identifier: MIT
// mocap fk IN [--frames all|i,j,k|A:B | --times t1,t2,...] [--end-sites|--no-end-sites]
//             [--schema mocap|oracle]: world positions (and rotations) of joint origins and end
// sites as JSON on stdout. The default schema is one for every format (README "fk JSON schema");
// --schema oracle prints the schema of the reference outputs in ../shared/oracles instead.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "command.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skeleton/resample.h"

namespace mocap::cli {

// glTF/GLB: node world transforms at arbitrary --times (cmd_fk_gltf.cpp).
int RunFkGltf(const std::string& file, const InputOptions& input, const std::string& times_text);

// "t1,t2,..." in seconds; nullopt on bad syntax or non-finite values (also for cmd_fk_gltf.cpp).
std::optional<std::vector<double>> ParseTimes(const std::string& text) {
  std::vector<double> out;
  size_t begin = 0;
  while (begin <= text.size()) {
    size_t end = text.find(',', begin);
    if (end == std::string::npos) end = text.size();
    double value = 0;
    const auto [ptr, ec] = std::from_chars(text.data() + begin, text.data() + end, value);
    if (ec != std::errc() || ptr != text.data() + end || !std::isfinite(value)) return std::nullopt;
    out.push_back(value);
    begin = end + 1;
  }
  return out;
}

namespace {

struct FkArgs {
  std::string file;
  std::string frames;
  std::string times;
  std::string schema = "mocap";
  bool end_sites = true;
  InputOptions input;
  OutputCoordinateOptions output;  // --out-units/--out-up/...: the coordinates of the mocap schema
};

using ojson = nlohmann::ordered_json;

ojson Point(const Vec3& p) { return ojson::array({p.x(), p.y(), p.z()}); }

bool WriteJson(const ojson& out) {
  const std::string text = JsonText(out);
  if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0) {
    std::fprintf(stderr, "mocap fk: error: cannot write to stdout\n");
    return false;
  }
  return true;
}

int RunFkOracle(const FkArgs& args);
int RunFkMocap(const FkArgs& args);

int RunFk(const FkArgs& args) {
  if (args.schema != "mocap" && args.schema != "oracle") {
    return UsageError("fk", "--schema: expected mocap or oracle, got '" + args.schema + "'");
  }
  if (!args.frames.empty() && !args.times.empty()) return UsageError("fk", "give --frames or --times, not both");
  if (args.schema == "oracle" && args.output.given()) {
    return UsageError("fk", "--schema oracle reports the file's own units and axes: no --out-units/--out-up");
  }
  return args.schema == "oracle" ? RunFkOracle(args) : RunFkMocap(args);
}

// The oracle schemas: BVH/ASF as in shared/oracles/bvh and asf_amc (frames), glTF as the
// three.js node-graph oracles (times, every node, glTF sampler semantics).
int RunFkOracle(const FkArgs& args) {
  const formats::FileFormat format = formats::FormatFromPath(args.file);
  if (format == formats::FileFormat::kGltf || format == formats::FileFormat::kGlb) {
    if (!args.frames.empty()) return UsageError("fk", "--schema oracle on glTF takes --times (the oracles' node graph)");
    return RunFkGltf(args.file, args.input, args.times);
  }
  if (!args.times.empty()) return UsageError("fk", "--schema oracle takes --frames for this format (the oracles' frames)");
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
  return WriteJson(out) ? kExitOk : kExitIo;
}

// What fk evaluates: frames of the clip (their times follow), or arbitrary times (frames null).
struct FkSamples {
  std::vector<int64_t> frames;  // empty with --times
  std::vector<double> times;
};

std::optional<FkSamples> ChooseSamples(const FkArgs& args, const formats::LoadedMotion& loaded, std::string& error) {
  const Clip& clip = loaded.motion.clip;
  FkSamples s;
  if (!args.times.empty()) {
    const auto times = ParseTimes(args.times);
    if (!times) {
      error = "--times: expected comma-separated finite seconds, got '" + args.times + "'";
      return std::nullopt;
    }
    s.times = *times;
    return s;
  }
  if (args.frames.empty()) {
    const int64_t declared = loaded.source.declared_frames;
    s.frames = DefaultFkFrames(std::min(declared >= 0 ? declared : clip.frame_count, clip.frame_count));
  } else {
    const std::optional<FrameSelection> selection = ParseFrameSelection(args.frames, clip.frame_count, error);
    if (!selection) {
      error = "--frames: " + error;
      return std::nullopt;
    }
    s.frames = selection->frames;
  }
  for (int64_t f : s.frames) s.times.push_back(clip.start_time_s + static_cast<double>(f) * clip.frame_time_s);
  return s;
}

// The keys of the common schema before the per-sample arrays: source, timing, samples, joints.
ojson CommonHeader(const FkArgs& args, const formats::LoadedMotion& loaded, const FkSamples& samples) {
  const Skeleton& skeleton = loaded.motion.skeleton;
  const Clip& clip = loaded.motion.clip;
  ojson out;
  out["schema"] = "mocap-fk-1";
  out["data"] = args.file;
  out["format"] = formats::FormatName(loaded.source.format);
  const std::string units = UnitsOf(loaded);
  out["units"] = units.empty() ? ojson("as written in the file") : ojson(units);
  // The coordinates of every position and rotation below (--out-units/--out-up, else the file's).
  out["meters_per_unit"] = skeleton.coords.unit_known() ? ojson(skeleton.coords.meters_per_unit) : ojson(nullptr);
  out["unit"] = UnitJson(skeleton.coords);
  out["axes"] = AxesJson(skeleton.coords);
  out["frame_count"] = clip.frame_count;
  out["declared_frame_count"] = loaded.source.declared_frames >= 0 ? ojson(loaded.source.declared_frames) : ojson(nullptr);
  out["frame_time"] = clip.frame_time_s;
  out["rate"] = clip.rate.ToString();
  out["start_time"] = clip.start_time_s;
  out["frames"] = samples.frames.empty() && !args.times.empty() ? ojson(nullptr) : ojson(samples.frames);
  out["times"] = samples.times;
  ojson joints = ojson::array(), parents = ojson::array();
  for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
    joints.push_back(skeleton.names[static_cast<size_t>(j)]);
    const int32_t p = skeleton.parents[static_cast<size_t>(j)];
    parents.push_back(p < 0 ? ojson(nullptr) : ojson(skeleton.names[static_cast<size_t>(p)]));
  }
  out["joints"] = std::move(joints);
  out["parents"] = std::move(parents);
  return out;
}

// One schema for every format, through the canonical motion (glTF: its sampled clip).
int RunFkMocap(const FkArgs& args) {
  int exit_code = kExitOk;
  std::optional<formats::LoadedMotion> loaded = LoadForCommand(args.file, args.input, exit_code);
  if (!loaded) return exit_code;
  CoordinateSystem reported;
  if (std::string error; !args.output.Resolve(loaded->motion.skeleton.coords, reported, error)) {
    return UsageError("fk", error);
  }
  ChangeCoordinates(loaded->motion, reported);
  const Skeleton& skeleton = loaded->motion.skeleton;
  const Clip& clip = loaded->motion.clip;
  std::string error;
  const std::optional<FkSamples> samples = ChooseSamples(args, *loaded, error);
  if (!samples) return UsageError("fk", error);

  ojson out = CommonHeader(args, *loaded, *samples);
  ojson positions = ojson::array(), rotations = ojson::array();
  std::vector<ojson> site_positions(skeleton.end_sites.size(), ojson::array());
  std::vector<Transform> local(static_cast<size_t>(skeleton.joint_count()));
  std::vector<Mat4> model(local.size());
  const size_t count = samples->times.size();
  ProgressBar progress("fk", static_cast<int64_t>(count));
  for (size_t i = 0; i < count; ++i) {
    if (!samples->frames.empty()) {
      for (int32_t j = 0; j < skeleton.joint_count(); ++j) local[static_cast<size_t>(j)] = clip.Local(samples->frames[i], j);
    } else {
      SampleLocalPose(clip, samples->times[i], ResampleOptions{}, local);
    }
    LocalToModelJob{skeleton.parents, local, model}.Run();
    ojson p = ojson::array(), r = ojson::array();
    for (const Mat4& m : model) {
      p.push_back(Point(m.topRightCorner<3, 1>()));
      Transform trs;
      // No orthogonalization (as fk --schema oracle on glTF): a sheared matrix gives the rotation
      // of its normalized columns; null where a scale is zero.
      if (DecomposeTrs(m, std::numeric_limits<double>::infinity(), trs) == TrsFit::kZeroScale) {
        r.push_back(nullptr);
      } else {
        r.push_back(ojson::array({trs.rotation.x(), trs.rotation.y(), trs.rotation.z(), trs.rotation.w()}));
      }
    }
    positions.push_back(std::move(p));
    rotations.push_back(std::move(r));
    for (size_t e = 0; e < skeleton.end_sites.size(); ++e) {
      const Mat4& m = model[static_cast<size_t>(skeleton.end_sites[e].parent)];
      site_positions[e].push_back(Point(m.topLeftCorner<3, 3>() * skeleton.end_sites[e].offset + m.topRightCorner<3, 1>()));
    }
    progress.Update(static_cast<int64_t>(i + 1));
  }
  progress.Finish();
  out["positions"] = std::move(positions);
  out["rotations"] = std::move(rotations);
  if (args.end_sites) {
    ojson sites = ojson::array();
    for (size_t e = 0; e < skeleton.end_sites.size(); ++e) {
      ojson site;
      site["parent"] = skeleton.names[static_cast<size_t>(skeleton.end_sites[e].parent)];
      site["name"] = skeleton.end_sites[e].name.empty() ? ojson(nullptr) : ojson(skeleton.end_sites[e].name);
      site["positions"] = std::move(site_positions[e]);
      sites.push_back(std::move(site));
    }
    out["end_sites"] = std::move(sites);
  }
  return WriteJson(out) ? kExitOk : kExitIo;
}

void SetupFk(CLI::App& app, int& exit_code) {
  auto [cmd, args] = AddSubcommand<FkArgs>(app, "fk",
      "World positions (and rotations) of joints and end sites as JSON", exit_code, RunFk);
  cmd->add_option("IN", args->file, "Motion file")->required();
  cmd->add_option("--frames", args->frames,
                  "all | i,j,k | A:B (0-based, inclusive); default: all frames when there are at most 12, "
                  "else the 12 frames round(i*(n-1)/11); glTF: frames of the sampled clip");
  cmd->add_option("--times", args->times,
                  "Comma-separated times in seconds, any format: poses interpolated between frames (slerp, linear)");
  cmd->add_option("--schema", args->schema,
                  "mocap (default): one schema for every format; oracle: the schema of ../shared/oracles "
                  "(BVH/ASF frames, or the glTF node graph at --times, default 12 times over the animation)");
  cmd->add_flag("--end-sites,!--no-end-sites", args->end_sites,
                "Include end-site positions (default; --no-end-sites leaves them out)");
  args->input.Register(*cmd);
  args->output.Register(*cmd, "the reported positions and rotations (mocap schema; default: the file's)");
}

MOCAP_REGISTER_COMMAND(30, SetupFk);

}  // namespace
}  // namespace mocap::cli
