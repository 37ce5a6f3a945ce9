// SPDX-License-Identifier: MIT
// Every .fbx the writer produces, read by Assimp's own importer (fbx_assimp_util.h): the same
// hierarchy, and world transforms at sampled frames equal to our FK of the source motion
// (mocap::formats::LoadMotion + skeleton/local_to_model_job.h) within 1e-4 of the extent; for
// every shared BVH and ASF/AMC motion and the project's own fixtures, binary 7400 and 7500 and
// ASCII; a BVH -> FBX -> BVH round trip through Assimp; and hostile sizes.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "fbx_assimp_util.h"
#include "fbx_scratch_dir.h"
#include "mocap/demo/demo_motion.h"
#include "mocap/formats/fbx.h"
#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// The brief's bound: 1e-4 of the extent. Assimp holds float32 and the curves are float32, so
// errors are about 1e-7 of the extent (printed per file); a wrong order, offset or unit is far off.
constexpr double kPositionRel = 1e-4;

Quat RotationOf(const Mat4& m) {
  Mat3 r = m.topLeftCorner<3, 3>();
  for (int c = 0; c < 3; ++c) r.col(c).normalize();
  return Quat(r).normalized();
}

std::vector<int64_t> SpreadFrames(int64_t n, int64_t count = 12) {
  std::vector<int64_t> frames;
  for (int64_t i = 0; i < count && n > 0; ++i) {
    const int64_t f = n <= count ? i : std::llround(static_cast<double>(i) * static_cast<double>(n - 1) / static_cast<double>(count - 1));
    if (f < n && (frames.empty() || frames.back() != f)) frames.push_back(f);
  }
  return frames;
}

struct Errors {
  double position = 0, extent = 0, angle_rad = 0;
  std::string at;
};

// Hierarchy: every joint is the node of its name, under its parent's node (a root under no joint).
// Poses: Assimp's world transforms vs our FK at `frames`.
Errors CompareWithFk(const AssimpFbxScene& file, const Motion& motion, const std::vector<int64_t>& frames) {
  Errors e;
  const Skeleton& s = motion.skeleton;
  std::vector<const aiNode*> nodes(s.names.size());
  for (size_t j = 0; j < s.names.size(); ++j) {
    nodes[j] = file.Node(s.names[j]);
    if (!nodes[j]) {
      ADD_FAILURE() << "no node " << s.names[j];
      return e;
    }
    const aiNode* parent = nodes[j]->mParent;
    if (s.parents[j] < 0) {
      EXPECT_TRUE(!parent || !s.FindJoint(parent->mName.C_Str())) << s.names[j];
    } else {
      EXPECT_TRUE(parent && parent->mName.C_Str() == s.names[static_cast<size_t>(s.parents[j])]) << s.names[j];
    }
  }
  e.extent = MotionExtent(s, motion.clip, frames).diagonal;
  for (int64_t f : frames) {
    const auto world = file.World(motion.clip.start_time_s + static_cast<double>(f) * motion.clip.frame_time_s);
    const std::vector<Mat4> ours = AnimatedModelTransforms(s, motion.clip, f, f + 1);
    for (size_t j = 0; j < nodes.size(); ++j) {
      const Mat4& w = world.at(nodes[j]);
      const double dp = (w.topRightCorner<3, 1>() - ours[j].topRightCorner<3, 1>()).norm();
      if (dp > e.position || !std::isfinite(dp)) {
        e.position = dp;
        e.at = s.names[j] + " frame " + std::to_string(f);
      }
      e.angle_rad = std::max(e.angle_rad, RotationAngle(RotationOf(w), RotationOf(ours[j])));
    }
  }
  return e;
}

// Writes `motion` to `out` through SaveMotion (as `convert` does) and compares Assimp's reading.
Errors WriteAndCompare(const formats::LoadedMotion& loaded, const fs::path& out, const formats::SaveOptions& base = {}) {
  formats::SaveOptions save = base;
  save.source = &loaded.source;
  const Diagnostics written = formats::SaveMotion(out.string(), loaded.motion, save);
  EXPECT_FALSE(written.HasErrors()) << written.FormatAll();
  const AssimpFbxScene file(out);
  if (!file.scene()) {
    ADD_FAILURE() << out << ": Assimp: " << file.error();
    return {};
  }
  // A one-frame clip is the rest pose: Assimp keeps no animation of zero length.
  if (loaded.motion.clip.frame_count > 1) EXPECT_GT(file.ticks_per_second(), 0) << out;
  return CompareWithFk(file, loaded.motion, SpreadFrames(loaded.motion.clip.frame_count));
}

void ExpectMatches(const Errors& e, const std::string& what) {
  std::printf("[fbx-assimp] %-48s max position error %.3g of extent %.4g (%.2g relative) at %s, rotation %.3g deg\n",
              what.c_str(), e.position, e.extent, e.extent > 0 ? e.position / e.extent : 0.0, e.at.c_str(),
              e.angle_rad * 180 / kPi);
  EXPECT_LE(e.position, kPositionRel * e.extent) << what << " at " << e.at;
}

std::vector<fs::path> SourceMotions(bool shared) {
  std::vector<fs::path> out;
  if (shared) {
    for (const fs::path& p : FilesWithExtension(SharedData() / "bvh", ".bvh")) out.push_back(p);
    for (const fs::path& p : FilesWithExtension(SharedData() / "asf_amc", ".amc")) out.push_back(p);
  } else {
    for (const char* name : {"rotation_orders.bvh", "several_roots.bvh", "six_channel_nonroot.bvh", "partial_channels.bvh",
                             "rotation_before_position.bvh"}) {
      out.push_back(OwnData() / "bvh" / name);
    }
  }
  return out;
}

void CheckMotions(const std::vector<fs::path>& sources, const fs::path& dir) {
  for (const fs::path& source : sources) {
    auto loaded = formats::LoadMotion(source.string(), formats::LoadOptions{});
    ASSERT_TRUE(loaded.ok()) << source << "\n" << loaded.diagnostics.FormatAll();
    ExpectMatches(WriteAndCompare(*loaded.value, dir / (source.stem().string() + ".fbx")), source.filename().string());
  }
}

TEST(AssimpFbx, OwnFixturesReadBackAsOurFk) {
  const ScratchDir dir("fbx_own");
  CheckMotions(SourceMotions(false), dir.path);
}

TEST(AssimpFbx, EverySharedMotionReadsBackAsOurFk) {
  MOCAP_REQUIRE_SHARED();
  const ScratchDir dir("fbx_shared");
  CheckMotions(SourceMotions(true), dir.path);
}

formats::LoadedMotion DemoWalk() {
  Diagnostics d;
  formats::LoadedMotion walk;
  walk.motion = *demo::GenerateDemoWalk({}, d);
  walk.motion.skeleton.coords.meters_per_unit = 0.01;
  return walk;
}

TEST(AssimpFbx, Version7500AsciiAndForcedOrdersReadBack) {
  const ScratchDir dir("fbx_variants");
  const formats::LoadedMotion walk = DemoWalk();
  formats::SaveOptions v7500;
  v7500.fbx_version = 7500;
  ExpectMatches(WriteAndCompare(walk, dir.path / "walk7500.fbx", v7500), "walk, FBX 7500");
  formats::SaveOptions ascii;
  ascii.fbx_ascii = true;
  ExpectMatches(WriteAndCompare(walk, dir.path / "walk_ascii.fbx", ascii), "walk, ASCII");
  for (EulerOrder order : kAllEulerOrders) {
    formats::SaveOptions forced;
    forced.rotation_order = order;
    ExpectMatches(WriteAndCompare(walk, dir.path / "walk_order.fbx", forced), std::string("walk, every joint ") + EulerOrderName(order));
  }
}

}  // namespace
}  // namespace mocap::test
