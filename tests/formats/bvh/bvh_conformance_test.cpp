// SPDX-License-Identifier: MIT
// BVH against independent references: the Blender oracles for every shared file, the Python
// FK for our own fixtures; BVH -> BVH round trips and re-expression in every rotation order.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "first_frame_load.h"
#include "mocap/base/file_io.h"
#include "mocap/base/sha256.h"
#include "mocap/formats/bvh.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Loaded {
  BvhDocument doc;
  Motion motion;
};

std::optional<Loaded> LoadBvh(const fs::path& path) {
  const std::string text = test::ReadText(path);
  ParseResult<BvhDocument> parsed = ParseBvh(text, path.string(), {});
  EXPECT_TRUE(parsed.ok()) << parsed.diagnostics.FormatAll();
  if (!parsed.ok()) return std::nullopt;
  ParseResult<Motion> canonical = ToCanonical(*parsed.value, path.string());
  EXPECT_TRUE(canonical.ok()) << canonical.diagnostics.FormatAll();
  if (!canonical.ok()) return std::nullopt;
  return Loaded{std::move(*parsed.value), std::move(*canonical.value)};
}

Vec3 JsonVec(const json& v) { return Vec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()); }

double LargestAbsCoordinate(const json& oracle) {
  double extent = 0;
  for (const json& frame : oracle["positions"]) {
    for (const json& p : frame) extent = std::max(extent, JsonVec(p).cwiseAbs().maxCoeff());
  }
  for (const json& site : oracle["end_sites"]) {
    for (const json& p : site["positions"]) extent = std::max(extent, JsonVec(p).cwiseAbs().maxCoeff());
  }
  return extent;
}

// Compares joint origins and end sites at the oracle's listed frames; returns the max error.
double CompareWithReference(const Motion& motion, const json& oracle, double tolerance, const std::string& label) {
  const Skeleton& skeleton = motion.skeleton;
  const auto joints = oracle["joints"].get<std::vector<std::string>>();
  EXPECT_EQ(joints, skeleton.names) << label;
  if (joints != skeleton.names) return INFINITY;
  for (size_t j = 0; j < joints.size(); ++j) {
    const json& p = oracle["parents"][j];
    const int32_t parent = skeleton.parents[j];
    EXPECT_EQ(p.is_null() ? std::string() : p.get<std::string>(), parent < 0 ? std::string() : skeleton.names[static_cast<size_t>(parent)])
        << label << " joint " << joints[j];
  }
  const json& sites = oracle["end_sites"];
  EXPECT_EQ(sites.size(), skeleton.end_sites.size()) << label;
  if (sites.size() != skeleton.end_sites.size()) return INFINITY;
  for (size_t e = 0; e < sites.size(); ++e) {
    EXPECT_EQ(sites[e]["parent"].get<std::string>(), skeleton.names[static_cast<size_t>(skeleton.end_sites[e].parent)]) << label;
  }
  test::ErrorStats stats;
  std::vector<Vec3> joint_positions, site_positions;
  const json& frames = oracle["frames"];
  for (size_t i = 0; i < frames.size(); ++i) {
    const int64_t f = frames[i].get<int64_t>();
    EXPECT_LT(f, motion.clip.frame_count) << label;
    if (f >= motion.clip.frame_count) return INFINITY;
    FramePositions(skeleton, motion.clip, f, joint_positions, site_positions);
    for (size_t j = 0; j < joint_positions.size(); ++j) {
      stats.Add((joint_positions[j] - JsonVec(oracle["positions"][i][j])).norm(),
                "frame " + std::to_string(f) + " joint " + joints[j]);
    }
    for (size_t e = 0; e < site_positions.size(); ++e) {
      stats.Add((site_positions[e] - JsonVec(sites[e]["positions"][i])).norm(),
                "frame " + std::to_string(f) + " end site of " + sites[e]["parent"].get<std::string>());
    }
  }
  EXPECT_LE(stats.max, tolerance) << label << ": " << stats.Summary();
  return stats.max;
}

std::vector<fs::path> SharedBvhFiles() { return test::FilesWithExtension(test::SharedData() / "bvh", ".bvh"); }

struct LabeledBvh {
  std::string label;  // the file name
  Loaded loaded;
};

// Every shared BVH file that loads (LoadBvh reports those that do not).
std::vector<LabeledBvh> LoadSharedBvhs() {
  std::vector<LabeledBvh> out;
  for (const fs::path& path : SharedBvhFiles()) {
    if (std::optional<Loaded> loaded = LoadBvh(path)) out.push_back({path.filename().string(), std::move(*loaded)});
  }
  return out;
}

TEST(BvhConformance, EverySharedFileMatchesBlenderOracle) {
  MOCAP_REQUIRE_SHARED();
  const auto files = SharedBvhFiles();
  ASSERT_FALSE(files.empty());
  for (const fs::path& path : files) {
    const fs::path rel = fs::relative(path, test::SharedData());
    const fs::path oracle_path = test::SharedOracles() / (rel.string() + ".json");
    if (!fs::exists(oracle_path)) {
      ADD_FAILURE() << "no oracle for " << rel << " at " << oracle_path;
      continue;
    }
    const json oracle = json::parse(test::ReadText(oracle_path));
    std::optional<Loaded> loaded = LoadBvh(path);
    if (!loaded) continue;
    EXPECT_EQ(loaded->doc.declared_frames, oracle["frame_count"].get<int64_t>()) << rel;
    EXPECT_EQ(loaded->doc.frame_time_s, oracle["frame_time"].get<double>()) << rel;
    const double extent = LargestAbsCoordinate(oracle);
    const double tolerance = std::max(1e-4, 2e-6 * extent);
    const double max_error = CompareWithReference(loaded->motion, oracle, tolerance, rel.string());
    std::printf("[ oracle   ] %-55s max %.3g (tolerance %.3g, extent %.4g)\n", rel.string().c_str(), max_error, tolerance, extent);
  }
}

TEST(BvhConformance, FixturesMatchPythonReference) {
  const auto files = test::FilesWithExtension(test::OwnData() / "bvh", ".bvh");
  int compared = 0;
  for (const fs::path& path : files) {
    const fs::path expected_path = path.string() + ".expected.json";
    if (!fs::exists(expected_path)) continue;
    const json expected = json::parse(test::ReadText(expected_path));
    std::optional<Loaded> loaded = LoadBvh(path);
    if (!loaded) continue;
    EXPECT_EQ(loaded->motion.clip.frame_count, expected["frame_count"].get<int64_t>()) << path.filename();
    const double extent = std::max(1.0, LargestAbsCoordinate(expected));
    CompareWithReference(loaded->motion, expected, 1e-12 * extent, path.filename().string());
    ++compared;
  }
  EXPECT_GE(compared, 6);
}

TEST(BvhConformance, LineEndingVariantsParseIdentically) {
  const fs::path dir = test::OwnData() / "bvh";
  const std::string base = WriteBvh(*ParseBvh(test::ReadText(dir / "several_roots.bvh"), "lf", {}).value);
  for (const char* name : {"several_roots_crlf.bvh", "several_roots_cr.bvh", "several_roots_mixed_endings.bvh"}) {
    ParseResult<BvhDocument> parsed = ParseBvh(test::ReadText(dir / name), name, {});
    ASSERT_TRUE(parsed.ok()) << parsed.diagnostics.FormatAll();
    EXPECT_EQ(parsed.diagnostics.warning_count(), 0u) << name;
    EXPECT_EQ(WriteBvh(*parsed.value), base) << name;
    EXPECT_EQ(parsed.value->joints[3].where.line, 20u) << name;  // JOINT Arm2
  }
}

void ExpectSameDocument(const BvhDocument& a, const BvhDocument& b, const std::string& label) {
  ASSERT_EQ(a.joints.size(), b.joints.size()) << label;
  for (size_t j = 0; j < a.joints.size(); ++j) {
    const auto& x = a.joints[j];
    const auto& y = b.joints[j];
    EXPECT_EQ(x.name, y.name) << label;
    EXPECT_EQ(x.parent, y.parent) << label;
    EXPECT_EQ(x.is_root_keyword, y.is_root_keyword) << label;
    EXPECT_EQ(std::memcmp(x.offset.data(), y.offset.data(), sizeof x.offset), 0) << label << " offset of " << x.name;
    EXPECT_EQ(x.channels, y.channels) << label << " channels of " << x.name;
    EXPECT_EQ(x.first_channel, y.first_channel) << label;
    ASSERT_EQ(x.end_sites.size(), y.end_sites.size()) << label;
    for (size_t e = 0; e < x.end_sites.size(); ++e) {
      EXPECT_EQ(std::memcmp(x.end_sites[e].offset.data(), y.end_sites[e].offset.data(), 24), 0) << label;
    }
  }
  EXPECT_EQ(a.channel_count, b.channel_count) << label;
  EXPECT_EQ(a.frame_count, b.frame_count) << label;
  EXPECT_EQ(a.frame_time_text, b.frame_time_text) << label;
  EXPECT_EQ(std::memcmp(&a.frame_time_s, &b.frame_time_s, sizeof(double)), 0) << label;
  ASSERT_EQ(a.motion.size(), b.motion.size()) << label;
  size_t differing = 0;
  for (size_t i = 0; i < a.motion.size(); ++i) differing += std::memcmp(&a.motion[i], &b.motion[i], sizeof(double)) != 0;
  EXPECT_EQ(differing, 0u) << label << ": motion values not bit-identical";
}

TEST(BvhRoundTrip, EverySharedFileIsValueExactAndIdempotent) {
  MOCAP_REQUIRE_SHARED();
  auto files = SharedBvhFiles();
  for (const fs::path& p : test::FilesWithExtension(test::OwnData() / "bvh", ".bvh")) {
    if (p.filename().string().rfind("hostile", 0) != 0) files.push_back(p);
  }
  for (const fs::path& path : files) {
    const std::string label = path.filename().string();
    ParseResult<BvhDocument> first = ParseBvh(test::ReadText(path), label, {});
    ASSERT_TRUE(first.ok()) << first.diagnostics.FormatAll();
    const std::string written = WriteBvh(*first.value);
    ParseResult<BvhDocument> second = ParseBvh(written, label + " (written)", {});
    ASSERT_TRUE(second.ok()) << second.diagnostics.FormatAll();
    EXPECT_LE(second.diagnostics.warning_count(), first.diagnostics.warning_count()) << label;
    ExpectSameDocument(*first.value, *second.value, label);
    EXPECT_EQ(WriteBvh(*second.value), written) << label << ": writing is not idempotent";
  }
}

// FK of two motions over all frames (every `step`-th), relative to the extent.
double MaxFkDifference(const Motion& a, const Motion& b, int64_t step = 1) {
  double worst = 0;
  std::vector<Vec3> ja, ea, jb, eb;
  for (int64_t f = 0; f < a.clip.frame_count; f += step) {
    FramePositions(a.skeleton, a.clip, f, ja, ea);
    FramePositions(b.skeleton, b.clip, f, jb, eb);
    if (ja.size() != jb.size() || ea.size() != eb.size()) return INFINITY;
    for (size_t j = 0; j < ja.size(); ++j) worst = std::max(worst, (ja[j] - jb[j]).norm());
    for (size_t e = 0; e < ea.size(); ++e) worst = std::max(worst, (ea[e] - eb[e]).norm());
  }
  return worst;
}

TEST(BvhReexpress, EveryOrderAndAutoKeepsFkAndContinuity) {
  MOCAP_REQUIRE_SHARED();
  for (const LabeledBvh& shared : LoadSharedBvhs()) {
    const std::string& label = shared.label;
    const Loaded* loaded = &shared.loaded;
    const Motion& input = loaded->motion;
    const double extent = std::max(1.0, MotionExtent(input.skeleton, input.clip).largest_abs_coordinate);
    const int64_t step = input.clip.frame_count > 500 ? 7 : 1;
    std::vector<std::optional<EulerOrder>> modes(kAllEulerOrders.begin(), kAllEulerOrders.end());
    modes.push_back(std::nullopt);  // auto
    for (const auto& mode : modes) {
      const std::string what = label + " " + (mode ? EulerOrderName(*mode) : "auto");
      BvhFromCanonicalOptions options;
      options.rotation_order = mode;
      options.rotation_order_auto = !mode;
      Diagnostics diagnostics;
      const BvhDocument doc = FromCanonical(input, options, diagnostics);
      EXPECT_FALSE(diagnostics.HasErrors()) << what;
      ParseResult<BvhDocument> reparsed = ParseBvh(WriteBvh(doc), what, {});
      ASSERT_TRUE(reparsed.ok()) << what << reparsed.diagnostics.FormatAll();
      ParseResult<Motion> output = ToCanonical(*reparsed.value);
      ASSERT_TRUE(output.ok()) << what;
      EXPECT_LE(MaxFkDifference(input, *output.value, step), test::kExactRel * extent) << what;
      // Euler continuity: no channel jumps by more than 180 degrees between frames.
      const BvhDocument& d = *reparsed.value;
      double worst_jump = 0;
      for (const auto& joint : d.joints) {
        for (size_t k = 0; k < joint.channels.size(); ++k) {
          if (IsPositionChannel(joint.channels[k])) continue;
          const size_t col = joint.first_channel + k;
          for (int64_t f = 1; f < d.frame_count; ++f) {
            worst_jump = std::max(worst_jump, std::abs(d.motion[static_cast<size_t>(f) * d.channel_count + col] -
                                                       d.motion[static_cast<size_t>(f - 1) * d.channel_count + col]));
          }
        }
        if (mode) {
          std::vector<BvhChannel> rotations;
          for (BvhChannel c : joint.channels) {
            if (!IsPositionChannel(c)) rotations.push_back(c);
          }
          ASSERT_EQ(rotations.size(), 3u) << what;
          EXPECT_EQ(EulerOrderFromAxes(ChannelAxis(rotations[2]), ChannelAxis(rotations[1]), ChannelAxis(rotations[0])), mode) << what;
        }
      }
      EXPECT_LE(worst_jump, 180.0) << what;
    }
  }
}

TEST(BvhReexpress, LayoutFromSourceKeepsChannelsAndFk) {
  MOCAP_REQUIRE_SHARED();
  for (const LabeledBvh& shared : LoadSharedBvhs()) {
    const std::string& label = shared.label;
    const Loaded* loaded = &shared.loaded;
    BvhFromCanonicalOptions options;
    options.layout = &loaded->doc;
    Diagnostics diagnostics;
    const BvhDocument doc = FromCanonical(loaded->motion, options, diagnostics);
    for (size_t j = 0; j < doc.joints.size(); ++j) {
      EXPECT_EQ(doc.joints[j].channels, loaded->doc.joints[j].channels) << label << " " << doc.joints[j].name;
    }
    EXPECT_EQ(doc.frame_time_text, loaded->doc.frame_time_text) << label;
    ParseResult<Motion> output = ToCanonical(*ParseBvh(WriteBvh(doc), label, {}).value);
    ASSERT_TRUE(output.ok());
    const double extent = std::max(1.0, MotionExtent(loaded->motion.skeleton, loaded->motion.clip).largest_abs_coordinate);
    EXPECT_LE(MaxFkDifference(loaded->motion, *output.value, 3), test::kExactRel * extent) << label;
    bool noted = false;
    for (const Diagnostic& d : diagnostics.items()) noted |= d.code == DiagCode::kLossy && d.severity == Severity::kNote;
    EXPECT_TRUE(noted) << label << ": no reconstruction error note";
  }
}

TEST(BvhReexpress, AutoOrderAvoidsGimbalLock) {
  // One joint rotating about Y by up to 90 degrees: any order with Y in the middle hits gimbal
  // lock; auto must pick an order that keeps Y first or last.
  const std::string text =
      "HIERARCHY\nROOT A\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Yrotation Xrotation\n\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\n"
      "MOTION\nFrames: 3\nFrame Time: 0.1\n0 0 10\n0 45 10\n0 90 10\n";
  ParseResult<Motion> m = ToCanonical(*ParseBvh(text, "t", {}).value);
  ASSERT_TRUE(m.ok());
  BvhFromCanonicalOptions options;
  options.rotation_order_auto = true;
  Diagnostics diagnostics;
  const BvhDocument doc = FromCanonical(*m.value, options, diagnostics);
  ASSERT_EQ(doc.joints[0].channels.size(), 6u);  // a root gets position channels
  EXPECT_NE(ChannelAxis(doc.joints[0].channels[4]), 1) << "middle rotation axis is Y";
}

TEST(BvhIo, SaveAndLoadThroughMotionIoKeepsLayout) {
  MOCAP_REQUIRE_SHARED();
  const fs::path input = test::SharedData() / "bvh" / "pybvh" / "bvh_example.bvh";
  ParseResult<LoadedMotion> loaded = LoadBvhFile(input.string(), {});
  ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  EXPECT_EQ(loaded.value->source.format, FileFormat::kBvh);
  EXPECT_EQ(loaded.value->source.frame_time_text, "0.033333");
  const fs::path dir = test::TempDir("bvh_io");
  SaveOptions save;
  save.source = &loaded.value->source;
  const Diagnostics saved = SaveBvhFile((dir / "out.bvh").string(), loaded.value->motion, save);
  EXPECT_FALSE(saved.HasErrors()) << saved.FormatAll();
  ParseResult<LoadedMotion> again = LoadBvhFile((dir / "out.bvh").string(), {});
  ASSERT_TRUE(again.ok()) << again.diagnostics.FormatAll();
  EXPECT_EQ(again.value->source.channels, loaded.value->source.channels);
  EXPECT_EQ(again.value->source.frame_time_text, "0.033333");
  const Motion& a = loaded.value->motion;
  EXPECT_LE(MaxFkDifference(a, again.value->motion), test::kExactRel * MotionExtent(a.skeleton, a.clip).largest_abs_coordinate);
  fs::remove_all(dir);
}

// ClipFrames::kFirst (info, validate): the whole load's skeleton, diagnostics, timing and first
// frame, bit for bit, with the file's frame count and duration, for every shared and own file.
TEST(BvhIo, FirstFrameLoadMatchesTheWholeLoad) {
  MOCAP_REQUIRE_SHARED();
  std::vector<fs::path> files = SharedBvhFiles();
  for (const fs::path& p : test::FilesWithExtension(test::OwnData() / "bvh", ".bvh")) files.push_back(p);
  ASSERT_FALSE(files.empty());
  for (const fs::path& path : files) {
    SCOPED_TRACE(path.string());
    const ParseResult<LoadedMotion> whole = LoadBvhFile(path.string(), {});
    LoadOptions first_only;
    first_only.clip_frames = ClipFrames::kFirst;
    const ParseResult<LoadedMotion> first = LoadBvhFile(path.string(), first_only);
    test::ExpectFirstFrameLoadMatches(whole, first);
    if (!whole.ok() || !first.ok()) continue;
    EXPECT_EQ(first.value->motion.clip.frame_count, std::min<int64_t>(whole.value->motion.clip.frame_count, 1));
  }
}

// A file large enough to be given back as it is parsed (kReleasableFileBytes and more), read on
// every core: its hash is the SHA-256 of its bytes though the parse gives the text back before
// the hash has read it (the hash reads those parts from the file), and the motion is the one
// parsed from the bytes in memory.
TEST(BvhIo, HashOfAFileGivenBackAsItIsParsed) {
  const fs::path dir = test::TempDir("bvh_io_release_hash");
  std::string text =
      "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "\tJOINT Chest\n\t{\n\t\tOFFSET 0 5 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
      "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 3 0\n\t\t}\n\t}\n}\nMOTION\n";
  std::string rows;
  uint32_t state = 12345;
  int frames = 0;
  while (rows.size() < static_cast<size_t>(kReleasableFileBytes) + (size_t{3} << 20)) {
    for (int k = 0; k < 9; ++k) {
      state = state * 1664525u + 1013904223u;
      rows += std::to_string(static_cast<int>(state >> 12) % 36000 / 100.0 - 180.0).substr(0, 8);
      rows += k < 8 ? ' ' : '\n';
    }
    ++frames;
  }
  text += "Frames: " + std::to_string(frames) + "\nFrame Time: 0.0083333\n" + rows;
  const fs::path path = dir / "large.bvh";
  Diagnostics written;
  ASSERT_TRUE(WriteFileBytes(path.string(), text, written)) << written.FormatAll();
  LoadOptions load;
  load.hash_source = true;
  const ParseResult<LoadedMotion> loaded = LoadBvhFile(path.string(), load);
  ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
  EXPECT_EQ(loaded.value->source.sha256, Sha256Hex(text));
  const ParseResult<BvhDocument> in_memory = ParseBvh(text, "large.bvh", BvhParseOptions{});
  ASSERT_TRUE(in_memory.ok());
  ParseResult<Motion> expected = ToCanonical(*in_memory.value, "large.bvh");
  ASSERT_TRUE(expected.ok());
  EXPECT_EQ(loaded.value->motion.clip.frame_count, frames);
  EXPECT_EQ(MaxFkDifference(loaded.value->motion, *expected.value), 0.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mocap::formats
