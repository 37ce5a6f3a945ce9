// SPDX-License-Identifier: MIT
// `mocap diff` across formats: every shared BVH and ASF/AMC file converted to .glb, .gltf, .bvh,
// .asf/.amc (and .dae and .fbx with Assimp) passes `diff SRC OUT` and `diff OUT SRC` at the default
// tolerances with the same figures either way round, and a copy of the source with one rotation
// channel of one frame changed by one degree fails against OUT and names that joint.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "cli_run.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// At most this many frames are converted (--frames 0:N-1): every file and format stays covered
// while the suite stays quick under the sanitizers. 600 frames are 5 s at 120 fps, long enough
// for float32 key times to lose their low bits.
constexpr int kFrames = 600;

struct Source {
  fs::path motion;
  fs::path asf;  // empty for BVH
};

std::vector<Source> Sources() {
  std::vector<Source> out;
  for (const fs::path& bvh : FilesWithExtension(SharedData() / "bvh", ".bvh")) out.push_back({bvh, {}});
  const fs::path amc = SharedData() / "asf_amc";
  for (const auto& [asf, motion] : std::vector<std::pair<std::string, std::string>>{{"cmu/01.asf", "cmu/01_01.amc"},
                                                                                      {"cmu/backflip.asf", "cmu/backflip.amc"},
                                                                                      {"cmu/charleston.asf", "cmu/charleston1.amc"},
                                                                                      {"endorphin/skeleton.asf", "endorphin/walking.amc"}}) {
    out.push_back({amc / motion, amc / asf});
  }
  return out;
}

std::vector<std::string> Tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string t; in >> t;) out.push_back(t);
  return out;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

std::string PlusOneDegree(const std::string& value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", std::stod(value) + 1.0);
  return buf;
}

// A BVH copy with the first rotation channel of the joint a third of the way down the hierarchy
// one degree more in one frame (a row in the middle of the converted range). Returns the joint.
std::string EditBvh(const fs::path& in, const fs::path& out, int frames) {
  std::vector<std::string> lines = Lines(ReadText(in));
  std::vector<std::pair<std::string, int>> rotation_channel;  // joint, channel index of its first rotation
  int channels = 0;
  std::string joint;
  size_t row = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::vector<std::string> t = Tokens(lines[i]);
    if (t.empty()) continue;
    if ((t[0] == "ROOT" || t[0] == "JOINT") && t.size() > 1) joint = t[1];
    if (t[0] == "CHANNELS" && t.size() > 1) {
      for (size_t c = 2; c < t.size(); ++c) {
        if (t[c].find("rotation") != std::string::npos) {
          rotation_channel.emplace_back(joint, channels + static_cast<int>(c) - 2);
          break;
        }
      }
      channels += std::stoi(t[1]);
    }
    if (t[0] == "Frame" && t.size() > 1 && t[1] == "Time:") row = i + 1;
  }
  EXPECT_GT(row, 0u);
  EXPECT_FALSE(rotation_channel.empty());
  const auto [name, channel] = rotation_channel[rotation_channel.size() / 3];
  const int rows = static_cast<int>(lines.size() - row);
  const size_t target = row + static_cast<size_t>(std::min(frames, rows) / 2);
  std::vector<std::string> values = Tokens(lines[target]);
  values[static_cast<size_t>(channel)] = PlusOneDegree(values[static_cast<size_t>(channel)]);
  std::string edited;
  for (const std::string& v : values) edited += (edited.empty() ? "" : " ") + v;
  lines[target] = edited;
  std::ofstream(out) << Joined(lines);
  return name;
}

// An AMC copy with the first dof of the bone a third of the way down the ASF, which must be a
// rotation dof, one degree more in the middle frame of the converted range. Returns the bone.
std::string EditAmc(const fs::path& asf, const fs::path& in, const fs::path& out, int frames) {
  std::vector<std::string> rotated_bones;
  std::string bone;
  for (const std::string& line : Lines(ReadText(asf))) {
    const std::vector<std::string> t = Tokens(line);
    if (t.size() > 1 && t[0] == "name") bone = t[1];
    if (t.size() > 1 && t[0] == "dof" && t[1][0] == 'r') rotated_bones.push_back(bone);
  }
  EXPECT_FALSE(rotated_bones.empty());
  const std::string name = rotated_bones[rotated_bones.size() / 3];
  std::vector<std::string> lines = Lines(ReadText(in));
  int frame = -1;
  const int target = std::min(frames, 100000) / 2;
  bool done = false;
  for (std::string& line : lines) {
    const std::vector<std::string> t = Tokens(line);
    if (t.size() == 1 && std::isdigit(static_cast<unsigned char>(t[0][0]))) ++frame;
    if (frame == target && t.size() > 1 && t[0] == name && !done) {
      std::string edited = t[0] + " " + PlusOneDegree(t[1]);
      for (size_t i = 2; i < t.size(); ++i) edited += " " + t[i];
      line = edited;
      done = true;
    }
  }
  EXPECT_TRUE(done) << name << " not found in frame " << target;
  std::ofstream(out) << Joined(lines);
  return name;
}

// "--skeleton ASF" for A and "--skeleton-b ASF" for B where they are AMC files, and `--fps RATE`
// when `rate` is given (the timing of an AMC written from a BVH; --fps would also resample the
// keyed formats, so it is given only for that pair).
std::string DiffArgs(const fs::path& a, const fs::path& asf_a, const fs::path& b, const fs::path& asf_b,
                     const std::string& rate) {
  std::string args = "diff " + ShellQuote(a) + " " + ShellQuote(b) + " --json";
  if (!asf_a.empty()) args += " --skeleton " + ShellQuote(asf_a);
  if (!asf_b.empty()) args += " --skeleton-b " + ShellQuote(asf_b);
  if (!rate.empty()) args += " --fps " + rate;
  return args;
}

std::vector<std::string> OutputExtensions() {
  std::vector<std::string> out = {".glb", ".gltf", ".bvh", ".amc"};
#ifdef MOCAP_HAVE_ASSIMP
  out.push_back(".dae");
  out.push_back(".fbx");  // mocap's writer; read back through Assimp
#endif
  return out;
}

// Frames in the source (BVH motion rows, AMC frame blocks) and, for a BVH, the frame time as
// written, read from the text so that no extra process runs per source.
struct SourceFacts {
  int frames = 0;
  double frame_time = 0;
};

SourceFacts Inspect(const Source& src) {
  SourceFacts facts;
  bool motion = false;
  for (const std::string& line : Lines(ReadText(src.motion))) {
    const std::vector<std::string> t = Tokens(line);
    if (t.empty()) continue;
    if (src.asf.empty()) {
      if (motion) ++facts.frames;
      if (t.size() > 2 && t[0] == "Frame" && t[1] == "Time:") {
        facts.frame_time = std::stod(t[2]);
        motion = true;
      }
    } else if (t.size() == 1 && std::isdigit(static_cast<unsigned char>(t[0][0]))) {
      ++facts.frames;
    }
  }
  return facts;
}

// One output format per test, so that ctest runs them in parallel.
class CliDiffFormats : public ::testing::TestWithParam<std::string> {};

TEST_P(CliDiffFormats, EveryConversionPassesBothWaysAndOneDegreeFails) {
  MOCAP_REQUIRE_SHARED();
  const std::string ext = GetParam();
  const TempDirGuard dir("diff_formats_" + ext.substr(1));
  const auto start = std::chrono::steady_clock::now();
  int checked = 0;
  for (const Source& src : Sources()) {
    const std::string stem = src.motion.parent_path().filename().string() + "_" + src.motion.stem().string();
    SCOPED_TRACE(src.motion.string());
    const std::string skeleton = src.asf.empty() ? "" : " --skeleton " + ShellQuote(src.asf);
    const SourceFacts facts = Inspect(src);
    ASSERT_GT(facts.frames, 0);
    const int frames = std::min(kFrames, facts.frames);
    const fs::path edited = dir.path / (stem + "_edited" + src.motion.extension().string());
    const std::string joint = src.asf.empty() ? EditBvh(src.motion, edited, frames)
                                              : EditAmc(src.asf, src.motion, edited, frames);
    // An AMC has no timing: one written from a BVH gets the BVH's exact one (1 / frame time,
    // every digit; "Frame Time: 0.0083333" is not 120 fps). An AMC source and its copies keep
    // the default 120.
    char rate[40] = "";
    if (src.asf.empty() && ext == ".amc") std::snprintf(rate, sizeof rate, "%.17g", 1.0 / facts.frame_time);
    const fs::path out = dir.path / (stem + ext);
    const fs::path out_asf = ext == ".amc" ? fs::path(out).replace_extension(".asf") : fs::path();
    const CliRun convert = RunMocap("convert " + ShellQuote(src.motion) + " " + ShellQuote(out) + skeleton +
                                    " --frames 0:" + std::to_string(frames - 1));
    ASSERT_EQ(convert.code, 0) << convert.err;
    const CliRun forward = RunMocap(DiffArgs(src.motion, src.asf, out, out_asf, rate));
    const CliRun backward = RunMocap(DiffArgs(out, out_asf, src.motion, src.asf, rate));
    EXPECT_EQ(forward.code, 0) << forward.out.substr(0, 600) << forward.err;
    EXPECT_EQ(backward.code, 0) << backward.out.substr(0, 600) << backward.err;
    const nlohmann::json f = ParseJson(forward.out), b = ParseJson(backward.out);
    ASSERT_FALSE(f.is_discarded() || b.is_discarded());
    EXPECT_EQ(f["frames_compared"], b["frames_compared"]);
    EXPECT_EQ(f["max"]["position"], b["max"]["position"]);
    EXPECT_NEAR(f["max"]["world_rotation_deg"].get<double>(), b["max"]["world_rotation_deg"].get<double>(), 1e-9);
    EXPECT_GE(f["frames_compared"].get<int>(), frames);

    const CliRun changed = RunMocap(DiffArgs(edited, src.asf, out, out_asf, rate));
    EXPECT_EQ(changed.code, 1) << changed.out.substr(0, 600) << changed.err;
    const nlohmann::json c = ParseJson(changed.out);
    ASSERT_FALSE(c.is_discarded()) << changed.err;
    EXPECT_EQ(c["worst_joint"], joint);
    EXPECT_NEAR(c["max"]["local_rotation_deg"].get<double>(), 1.0, 1e-3);
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(Sources().size()));
  EXPECT_GE(checked, 20);  // 16 BVH and 4 ASF/AMC in the shared data
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("[ info ] %s: %d sources checked in %.1f s\n", ext.c_str(), checked, seconds);
}

INSTANTIATE_TEST_SUITE_P(EveryOutput, CliDiffFormats, ::testing::ValuesIn(OutputExtensions()),
                         [](const ::testing::TestParamInfo<std::string>& param_info) { return param_info.param.substr(1); });

}  // namespace
}  // namespace mocap::test
