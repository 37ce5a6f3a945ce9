// SPDX-License-Identifier: MIT
// The CLI's JSON reports parsed with nlohmann-json: every key README documents is there, and the
// figures agree with what the same run wrote (as `info`, `fk` read it) and with each other.
// convert --report and retarget --report (files), info/fk/validate/diff --json (stdout). The
// VAT sidecar: readback_cache_test.
#include <gtest/gtest.h>

#include <algorithm>

#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void ExpectKeys(const json& j, std::initializer_list<const char*> keys, const std::string& what) {
  ASSERT_TRUE(j.is_object()) << what << ": " << j.dump().substr(0, 200);
  for (const char* key : keys) EXPECT_TRUE(j.contains(key)) << what << " has no \"" << key << "\"";
}

json Info(const std::string& args) {
  const CliRun run = RunMocap("info --json " + args);
  EXPECT_EQ(run.code, 0) << run.err;
  return ParseJson(run.out);
}

json FileJson(const fs::path& path) {
  const json j = json::parse(ReadText(path), nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << path;
  return j;
}

void ExpectDiagnosticEntry(const json& d) {
  ExpectKeys(d, {"code", "code_number", "severity", "file", "line", "column", "message", "count", "text"},
             "diagnostic");
  EXPECT_NE(d["text"].get<std::string>().find(d["message"].get<std::string>()), std::string::npos) << d;
}

// Resampled to 24 fps (unfiltered), centimetres to metres, +y up to +z up: the report's timing is the
// output's (as info reads it), its coordinates section maps the source's poses onto the
// output's (output = scale x axis_change x input, checked on every joint at the frames where
// both have a key), and its losses are its GEN004 diagnostics. Under --strict the report
// still comes, saying exit 1.
TEST(ReportsReadback, ConvertReport) {
  const TempDirGuard dir("readback_report_convert");
  const fs::path walk = dir.path / "walk.bvh", out = dir.path / "out.bvh", report = dir.path / "report.json";
  ASSERT_EQ(RunMocap("demo " + ShellQuote(walk)).code, 0);
  const std::string options = " --fps 24 --no-filter --units cm --out-units m --out-up z --report ";
  const CliRun run = RunMocap("convert " + ShellQuote(walk) + " " + ShellQuote(out) + options + ShellQuote(report));
  ASSERT_EQ(run.code, 0) << run.err;
  const json r = FileJson(report);
  ExpectKeys(r, {"input", "output", "exit_code", "strict", "lossy", "losses", "timing", "coordinates", "diagnostics"},
             "report");
  EXPECT_EQ(r["input"], walk.string());
  EXPECT_EQ(r["output"], out.string());
  EXPECT_EQ(r["exit_code"], 0);
  EXPECT_EQ(r["strict"], false);
  EXPECT_EQ(r["lossy"], true);  // downsampling
  const json& t = r["timing"];
  ExpectKeys(t,
             {"source_rate", "source_frame_time", "source_frames", "output_rate", "output_frame_time", "output_frames",
              "resampled", "interpolation", "low_pass_filter", "time_scale"},
             "timing");
  const json src = Info(ShellQuote(walk) + " --units cm"), dst = Info(ShellQuote(out) + " --units m --up z");
  EXPECT_EQ(t["source_rate"], src["rate"]);
  EXPECT_EQ(t["source_frame_time"], src["frame_time"]);
  EXPECT_EQ(t["source_frames"], src["frame_count"]);
  EXPECT_EQ(t["output_rate"], dst["rate"]);
  EXPECT_EQ(t["output_rate"], "24");
  EXPECT_EQ(t["output_frame_time"], dst["frame_time"]);
  EXPECT_EQ(t["output_frames"], dst["frame_count"]);
  EXPECT_EQ(t["output_frames"], 49);  // 2 s at 24 fps, both ends
  EXPECT_EQ(t["resampled"], true);
  EXPECT_EQ(t["interpolation"], "slerp");
  EXPECT_EQ(t["low_pass_filter"], false);
  EXPECT_EQ(t["time_scale"], 1.0);
  const json& c = r["coordinates"];
  ExpectKeys(c, {"input", "output", "scale", "axis_change"}, "coordinates");
  EXPECT_EQ(c["input"]["unit"], src["unit"]);
  EXPECT_EQ(c["output"]["unit"]["meters_per_unit"], 1.0);
  EXPECT_EQ(c["output"]["axes"]["up"], "+z");
  Mat3 axes;
  for (int i = 0; i < 3; ++i) axes.row(i) = JsonVec3(c["axis_change"][static_cast<size_t>(i)]).transpose();
  // Output frames 0, 24, 48 lie at 0, 1 and 2 s: source frames 0, 30 and 60, reproduced exactly
  // (no low-pass filter).
  const FkModel a = RunFk(ShellQuote(walk) + " --frames 0,30,60"), b = RunFk(ShellQuote(out) + " --frames 0,24,48");
  ASSERT_EQ(a.joints, b.joints);
  ErrorStats err;
  for (size_t s = 0; s < 3; ++s) {
    for (size_t j = 0; j < a.joints.size(); ++j)
      err.Add((b.positions[s][j] - c["scale"].get<double>() * axes * a.positions[s][j]).norm());
  }
  EXPECT_LE(err.max, 1e-12) << err.Summary();  // metres
  size_t losses_listed = 0;
  for (const json& loss : r["losses"]) {
    ExpectDiagnosticEntry(loss);
    EXPECT_EQ(loss["code"], "GEN004");
    losses_listed += std::count(r["diagnostics"].begin(), r["diagnostics"].end(), loss) > 0;
  }
  EXPECT_GT(losses_listed, 0u);
  EXPECT_EQ(losses_listed, r["losses"].size());
  for (const json& d : r["diagnostics"]) ExpectDiagnosticEntry(d);

  const fs::path refused = dir.path / "refused.bvh", strict_report = dir.path / "strict.json";
  EXPECT_EQ(
      RunMocap("convert --strict " + ShellQuote(walk) + " " + ShellQuote(refused) + options + ShellQuote(strict_report))
          .code,
      1);
  EXPECT_FALSE(fs::exists(refused));
  const json s = FileJson(strict_report);
  EXPECT_EQ(s["exit_code"], 1);
  EXPECT_EQ(s["strict"], true);
  EXPECT_EQ(s["lossy"], true);
}

// The walk onto itself and onto itself in metres: the mapping covers every role the walk has,
// the root scale is the ratio of the leg lengths, and the quality figures are consistent.
TEST(ReportsReadback, RetargetReport) {
  const TempDirGuard dir("readback_report_retarget");
  const fs::path walk = dir.path / "walk.bvh", metres = dir.path / "walk_m.bvh";
  ASSERT_EQ(RunMocap("demo " + ShellQuote(walk)).code, 0);
  ASSERT_EQ(RunMocap("convert " + ShellQuote(walk) + " " + ShellQuote(metres) + " --units cm --out-units m").code, 0);
  for (const fs::path& target : {walk, metres}) {
    SCOPED_TRACE(target.filename().string());
    const fs::path report = dir.path / ("report_" + target.stem().string() + ".json");
    const CliRun run = RunMocap("retarget " + ShellQuote(walk) + " --to " + ShellQuote(target) + " -o " +
                                ShellQuote(dir.path / "out.bvh") + " --report " + ShellQuote(report));
    ASSERT_EQ(run.code, 0) << run.err;
    const json r = FileJson(report);
    ExpectKeys(r,
               {"source_file", "target_file", "source_preset", "target_preset", "roles", "mapped_pairs", "root_scale",
                "ground_offset", "source_leg_length", "target_leg_length", "bone_directions", "feet", "warnings"},
               "report");
    EXPECT_EQ(r["source_file"], walk.string());
    EXPECT_EQ(r["target_file"], target.string());
    const auto mapped =
        std::count_if(r["roles"].begin(), r["roles"].end(), [](const json& role) { return role["mapped"] == true; });
    EXPECT_EQ(r["mapped_pairs"], mapped);
    EXPECT_EQ(mapped, 21);  // every joint of the walk has a role
    EXPECT_NEAR(r["root_scale"].get<double>(),
                r["target_leg_length"].get<double>() / r["source_leg_length"].get<double>(), 1e-12);
    EXPECT_NEAR(r["root_scale"].get<double>(), target == walk ? 1.0 : 0.01, 1e-12);
    const json& bones = r["bone_directions"];
    ExpectKeys(bones, {"bones", "mean_deg", "max_deg", "worst_bone"}, "bone_directions");
    EXPECT_GT(bones["bones"].get<int>(), 10);
    EXPECT_LE(bones["mean_deg"].get<double>(), bones["max_deg"].get<double>());
    EXPECT_LT(bones["max_deg"].get<double>(), 1e-9);  // the same proportions
    ExpectKeys(r["feet"], {"mode", "source_skating", "target_skating_before", "target_skating_after"}, "feet");
  }
}

// info, fk and validate of the same file agree on joints and frames; fk's keys come in the
// documented order and its times follow from its frames.
TEST(ReportsReadback, InfoFkAndValidateJson) {
  const TempDirGuard dir("readback_report_stdout");
  const fs::path walk = dir.path / "walk.bvh";
  ASSERT_EQ(RunMocap("demo " + ShellQuote(walk)).code, 0);
  const json info = Info(ShellQuote(walk) + " --units cm");
  ExpectKeys(info,
             {"joints", "end_sites", "frame_count", "declared_frame_count", "frame_time", "frame_time_text", "rate",
              "fps", "duration_s", "units", "meters_per_unit", "unit", "axes", "rest_height", "rest_height_m"},
             "info");
  for (const json& j : info["joints"]) {
    ExpectKeys(j, {"name", "parent", "depth", "channels", "rest_translation", "translation_animated"}, "info joint");
  }
  ExpectKeys(info["unit"], {"meters_per_unit", "unit", "origin"}, "info unit");
  ExpectKeys(info["axes"], {"up", "forward", "handedness", "origin"}, "info axes");
  EXPECT_DOUBLE_EQ(info["duration_s"].get<double>(),
                   (info["frame_count"].get<double>() - 1) * info["frame_time"].get<double>());
  EXPECT_DOUBLE_EQ(info["rest_height_m"].get<double>(),
                   info["rest_height"].get<double>() * info["meters_per_unit"].get<double>());

  const CliRun fk_run = RunMocap("fk " + ShellQuote(walk) + " --units cm --frames 0,7,60");
  ASSERT_EQ(fk_run.code, 0) << fk_run.err;
  const json fk = ParseJson(fk_run.out);
  ASSERT_FALSE(fk.is_discarded());
  std::vector<std::string> keys;  // in the order printed
  const nlohmann::ordered_json printed = nlohmann::ordered_json::parse(fk_run.out);
  for (auto it = printed.begin(); it != printed.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys,
            (std::vector<std::string>{"schema", "data", "format", "units", "meters_per_unit", "unit", "axes",
                                      "frame_count", "declared_frame_count", "frame_time", "rate", "start_time",
                                      "frames", "times", "joints", "parents", "positions", "rotations", "end_sites"}));
  EXPECT_EQ(fk["schema"], "mocap-fk-1");
  EXPECT_EQ(fk["unit"], info["unit"]);
  EXPECT_EQ(fk["frame_count"], info["frame_count"]);
  EXPECT_EQ(fk["rate"], info["rate"]);
  ASSERT_EQ(fk["joints"].size(), info["joints"].size());
  for (size_t j = 0; j < fk["joints"].size(); ++j) {
    EXPECT_EQ(fk["joints"][j], info["joints"][j]["name"]);
    EXPECT_EQ(fk["parents"][j], info["joints"][j]["parent"]);
  }
  for (size_t s = 0; s < 3; ++s) {
    EXPECT_DOUBLE_EQ(fk["times"][s].get<double>(),
                     fk["start_time"].get<double>() + fk["frames"][s].get<double>() * fk["frame_time"].get<double>());
    EXPECT_EQ(fk["positions"][s].size(), fk["joints"].size());
    for (const json& q : fk["rotations"][s]) EXPECT_NEAR(JsonQuat(q).norm(), 1.0, 1e-12);
  }
  ASSERT_EQ(fk["end_sites"].size(), info["end_sites"].size());
  for (const json& e : fk["end_sites"]) EXPECT_EQ(e["positions"].size(), 3u);

  const CliRun v = RunMocap("validate --json " + ShellQuote(CliData("frames_header_too_small.bvh")));
  const json valid = ParseJson(v.out);
  ExpectKeys(valid,
             {"file", "format", "valid", "strict", "error_count", "warning_count", "joint_count", "frame_count",
              "diagnostics"},
             "validate");
  const auto count = [&](const char* severity) {
    return std::count_if(valid["diagnostics"].begin(), valid["diagnostics"].end(),
                         [&](const json& d) { return d["severity"] == severity; });
  };
  EXPECT_EQ(valid["error_count"], count("error"));
  EXPECT_EQ(valid["warning_count"], count("warning"));
  for (const json& d : valid["diagnostics"]) ExpectDiagnosticEntry(d);
  const json bad = Info(ShellQuote(CliData("frames_header_too_small.bvh")));
  EXPECT_EQ(valid["joint_count"], bad["joint_count"]);
  EXPECT_EQ(valid["frame_count"], bad["frame_count"]);
}

// diff of the walk against its glTF: the totals are the largest per-joint figures, the worst
// joint is the one with the largest local rotation error, the verdict follows the tolerances.
TEST(ReportsReadback, DiffJson) {
  const TempDirGuard dir("readback_report_diff");
  const fs::path walk = dir.path / "walk.bvh", glb = dir.path / "walk.glb";
  ASSERT_EQ(RunMocap("demo " + ShellQuote(walk)).code, 0);
  ASSERT_EQ(RunMocap("demo " + ShellQuote(glb)).code, 0);
  const CliRun run = RunMocap("diff " + ShellQuote(walk) + " " + ShellQuote(glb) + " --units cm --json");
  ASSERT_EQ(run.code, 0) << run.out << run.err;
  const json d = ParseJson(run.out);
  ExpectKeys(
      d,
      {"a", "b", "pass", "frames_compared", "interpolated_a", "interpolated_b", "resampled", "time_range", "unit",
       "extent", "shell_distance", "tolerance", "max", "worst_joint", "joints", "unmatched_a", "unmatched_b"},
      "diff");
  ExpectKeys(d["max"], {"position", "world_rotation_deg", "local_rotation_deg", "virtual_vertex"}, "diff max");
  EXPECT_EQ(d["frames_compared"], 61);
  EXPECT_EQ(d["time_range"], json({0.0, 2.0}));
  EXPECT_EQ(d["unit"], "m");
  ASSERT_EQ(d["joints"].size(), 21u);
  double position = 0, world = 0, local = -1;
  std::string worst;
  for (const json& j : d["joints"]) {
    ExpectKeys(j,
               {"a", "b", "max_position", "mean_position", "max_world_rotation_deg", "max_local_rotation_deg",
                "max_virtual_vertex", "worst_time_s", "worst_frame"},
               "diff joint");
    EXPECT_LE(j["mean_position"].get<double>(), j["max_position"].get<double>());
    EXPECT_NEAR(j["worst_time_s"].get<double>(), j["worst_frame"].get<double>() / 30.0, 1e-12);
    position = std::max(position, j["max_position"].get<double>());
    world = std::max(world, j["max_world_rotation_deg"].get<double>());
    if (j["max_local_rotation_deg"].get<double>() > local) {
      local = j["max_local_rotation_deg"].get<double>();
      worst = j["a"].get<std::string>();
    }
  }
  EXPECT_EQ(d["max"]["position"].get<double>(), position);
  EXPECT_EQ(d["max"]["world_rotation_deg"].get<double>(), world);
  EXPECT_EQ(d["max"]["local_rotation_deg"].get<double>(), local);
  EXPECT_EQ(d["worst_joint"], worst);
  EXPECT_EQ(d["pass"], position <= d["tolerance"]["position"].get<double>() &&
                           world <= d["tolerance"]["rotation_deg"].get<double>() &&
                           local <= d["tolerance"]["rotation_deg"].get<double>());
  EXPECT_EQ(d["pass"], true);
}

}  // namespace
}  // namespace mocap::test
