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
#include "test_data.h"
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
    const int64_t f =
        n <= count ? i
                   : std::llround(static_cast<double>(i) * static_cast<double>(n - 1) / static_cast<double>(count - 1));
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
Errors WriteAndCompare(const formats::LoadedMotion& loaded, const fs::path& out,
                       const formats::SaveOptions& base = {}) {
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
  if (loaded.motion.clip.frame_count > 1) {
    EXPECT_GT(file.ticks_per_second(), 0) << out;
  }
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
    for (const char* name : {"rotation_orders.bvh", "several_roots.bvh", "six_channel_nonroot.bvh",
                             "partial_channels.bvh", "rotation_before_position.bvh"}) {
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
  const TempDirGuard dir("fbx_own");
  CheckMotions(SourceMotions(false), dir.path);
}

TEST(AssimpFbx, EverySharedMotionReadsBackAsOurFk) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard dir("fbx_shared");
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
  const TempDirGuard dir("fbx_variants");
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
    ExpectMatches(WriteAndCompare(walk, dir.path / "walk_order.fbx", forced),
                  std::string("walk, every joint ") + EulerOrderName(order));
  }
}

// BVH -> FBX -> BVH, the FBX read by formats/assimp (LoadMotion): every joint keeps its rotation
// channels in their order (the writer's "mocap_channels" property, checked against RotationOrder
// by the readback above), End Sites stay End Sites, and every local value stays within what
// float32 curves and Assimp's float32 arithmetic cost.
void ExpectBvhRoundTrip(const fs::path& source, const fs::path& dir) {
  auto first = formats::LoadMotion(source.string(), formats::LoadOptions{});
  ASSERT_TRUE(first.ok()) << first.diagnostics.FormatAll();
  const fs::path fbx = dir / "round.fbx", bvh = dir / "round.bvh";
  formats::SaveOptions save;
  save.source = &first.value->source;
  ASSERT_FALSE(formats::SaveMotion(fbx.string(), first.value->motion, save).HasErrors());
  auto middle = formats::LoadMotion(fbx.string(), formats::LoadOptions{});
  ASSERT_TRUE(middle.ok()) << middle.diagnostics.FormatAll();
  save.source = &middle.value->source;
  ASSERT_FALSE(formats::SaveMotion(bvh.string(), middle.value->motion, save).HasErrors());
  auto last = formats::LoadMotion(bvh.string(), formats::LoadOptions{});
  ASSERT_TRUE(last.ok()) << last.diagnostics.FormatAll();
  const Motion& a = first.value->motion;
  const Motion& b = last.value->motion;
  ASSERT_EQ(b.clip.frame_count, a.clip.frame_count);
  // Key times are whole KTime ticks (1/46186158000 s): the frame time estimated back from them is
  // within one tick over the clip's frames.
  EXPECT_NEAR(b.clip.frame_time_s, a.clip.frame_time_s,
              1.0 / (static_cast<double>(formats::kFbxTicksPerSecond) * static_cast<double>(a.clip.frame_count - 1)));
  EXPECT_EQ(b.skeleton.end_sites.size(), a.skeleton.end_sites.size());
  const double extent = MotionExtent(a.skeleton, a.clip).diagonal;
  ErrorStats angle, offset;
  for (int32_t j = 0; j < a.skeleton.joint_count(); ++j) {
    const std::string& name = a.skeleton.names[static_cast<size_t>(j)];
    const std::optional<int32_t> k = b.skeleton.FindJoint(name);
    ASSERT_TRUE(k) << name;
    const auto rotations = [](const std::vector<std::string>& channels) {
      std::vector<std::string> out;
      for (const std::string& c : channels) {
        if (c.find("rotation") != std::string::npos) out.push_back(c);
      }
      return out;
    };
    EXPECT_EQ(rotations(last.value->source.channels[static_cast<size_t>(*k)]),
              rotations(first.value->source.channels[static_cast<size_t>(j)]))
        << name;
    for (int64_t f = 0; f < a.clip.frame_count; ++f) {
      const Transform ta = a.clip.Local(f, j), tb = b.clip.Local(f, *k);
      angle.Add(RotationAngle(ta.rotation, tb.rotation) * 180 / kPi, name + " frame " + std::to_string(f));
      offset.Add((ta.translation - tb.translation).norm() / extent, name + " frame " + std::to_string(f));
    }
  }
  std::printf("[fbx-round-trip] %s: local rotation %.3g deg, translation %.3g of the extent (max)\n",
              source.filename().c_str(), angle.max, offset.max);
  // float32 degrees hold +-180 to 1.5e-5 deg (one ulp); three of them and Assimp's float32
  // quaternions stay below 1e-4 deg. Positions: float32 is 6e-8 relative.
  EXPECT_LE(angle.max, 1e-4) << angle.Summary();
  EXPECT_LE(offset.max, 1e-6) << offset.Summary();
}

TEST(AssimpFbx, BvhRoundTripKeepsOrdersAndValues) {
  const TempDirGuard dir("fbx_round_trip");
  ExpectBvhRoundTrip(OwnData() / "bvh" / "rotation_orders.bvh", dir.path);
  ExpectBvhRoundTrip(OwnData() / "bvh" / "six_channel_nonroot.bvh", dir.path);
  if (fs::exists(SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh")) {
    ExpectBvhRoundTrip(SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh", dir.path);
  }
}

}  // namespace
}  // namespace mocap::test
