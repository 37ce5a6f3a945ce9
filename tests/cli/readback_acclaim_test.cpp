// SPDX-License-Identifier: MIT
// The CLI's ASF/AMC outputs (demo, convert, retarget; an .asf alone). No reader but ours exists
// in Debian, so ours reads them back for value equality with the motion that was written: every
// joint by name, under its joint parent, at the same rest position, and at every frame the same
// world position and rotation; the written timing and declared unit. (Rewritten shared AMC files
// against the independent AMCParser oracle: readback_oracle_test.cpp.)
#include <gtest/gtest.h>

#include <tuple>

#include "mocap/demo/demo_motion.h"
#include "mocap/formats/motion_io.h"
#include "readback_util.h"

namespace mocap::test {
namespace {

namespace fs = std::filesystem;

// ASF/AMC text carries every double to its shortest round-trip text, angles re-expressed in
// degrees: FK agrees to ~1e-13 of the extent (README's diff table: 1.3e-13, 4e-11 deg).
constexpr double kTextRel = 1e-10;
constexpr double kTextAngleRad = 1e-9;

Motion LoadAmc(const fs::path& amc, const FrameRate& rate) {
  formats::LoadOptions options;
  options.skeleton_path = fs::path(amc).replace_extension(".asf").string();
  options.fps = rate;
  auto loaded = formats::LoadMotion(amc.string(), options);
  EXPECT_TRUE(loaded.ok()) << amc << "\n" << loaded.diagnostics.FormatAll();
  return loaded.ok() ? std::move(loaded.value->motion) : Motion{};
}

// The nearest ancestor of joint j of `s` whose name `names_of` knows (-1: none).
template <class Known>
int32_t NamedAncestor(const Skeleton& s, int32_t j, Known known) {
  for (int32_t p = s.parents[static_cast<size_t>(j)]; p >= 0; p = s.parents[static_cast<size_t>(p)]) {
    if (known(s.names[static_cast<size_t>(p)])) return p;
  }
  return -1;
}

// Every joint of `source` is a joint of `written` of the same name whose nearest named ancestor
// is its parent's namesake (an ASF may add a root and offset bones); rest positions (relative
// to the root joint) and rotations equal after `scale` (source units to written units); with
// `frames`, also the frame count and time and every frame's world positions and rotations.
void ExpectSamePoses(const Motion& source, const Motion& written, double scale, bool frames = true) {
  ASSERT_GT(source.skeleton.joint_count(), 0);
  ASSERT_GT(written.skeleton.joint_count(), 0);
  if (frames) {
    ASSERT_EQ(written.clip.frame_count, source.clip.frame_count);
    EXPECT_NEAR(written.clip.frame_time_s, source.clip.frame_time_s, 1e-15);
  }
  std::vector<int32_t> match(static_cast<size_t>(source.skeleton.joint_count()));
  const auto in_source = [&](const std::string& n) { return source.skeleton.FindJoint(n).has_value(); };
  for (int32_t j = 0; j < source.skeleton.joint_count(); ++j) {
    const std::string& name = source.skeleton.names[static_cast<size_t>(j)];
    const auto k = written.skeleton.FindJoint(name);
    ASSERT_TRUE(k.has_value()) << "no joint " << name;
    match[static_cast<size_t>(j)] = *k;
    const int32_t p = source.skeleton.parents[static_cast<size_t>(j)];
    const int32_t q = NamedAncestor(written.skeleton, *k, in_source);
    EXPECT_EQ(q < 0 ? "" : written.skeleton.names[static_cast<size_t>(q)],
              p < 0 ? "" : source.skeleton.names[static_cast<size_t>(p)])
        << name;
  }
  const Extent extent = MotionExtent(source.skeleton, source.clip);
  const size_t ns = static_cast<size_t>(source.skeleton.joint_count()),
               nw = static_cast<size_t>(written.skeleton.joint_count());
  ErrorStats pos, angle;
  // `origin`: positions relative to the first joint's (the rest pose's root translation is
  // replaced by the animated one in both formats, and an ASF root's rest position is 0).
  const auto compare = [&](const std::vector<Mat4>& a, const std::vector<Mat4>& b, size_t fa, size_t fb, bool origin,
                           const std::string& at) {
    const Vec3 oa = origin ? Vec3(a[fa * ns].topRightCorner<3, 1>()) : Vec3::Zero();
    const Vec3 ob = origin ? Vec3(b[fb * nw + static_cast<size_t>(match[0])].topRightCorner<3, 1>()) : Vec3::Zero();
    for (size_t j = 0; j < ns; ++j) {
      const Mat4& x = a[fa * ns + j];
      const Mat4& y = b[fb * nw + static_cast<size_t>(match[j])];
      pos.Add((Vec3(y.topRightCorner<3, 1>()) - ob - scale * (Vec3(x.topRightCorner<3, 1>()) - oa)).norm(),
              source.skeleton.names[j] + at);
      angle.Add(RotationAngle(Quat(Mat3(y.topLeftCorner<3, 3>())), Quat(Mat3(x.topLeftCorner<3, 3>()))),
                source.skeleton.names[j] + at);
    }
  };
  compare(RestModelTransforms(source.skeleton), RestModelTransforms(written.skeleton), 0, 0, true, " at rest");
  const std::vector<Mat4> a = AnimatedModelTransforms(source.skeleton, source.clip, 0, source.clip.frame_count);
  const std::vector<Mat4> b = AnimatedModelTransforms(written.skeleton, written.clip, 0, written.clip.frame_count);
  for (size_t f = 0; frames && f < static_cast<size_t>(source.clip.frame_count); ++f) {
    compare(a, b, f, f, false, " frame " + std::to_string(f));
  }
  std::printf("[readback] ASF/AMC vs source: max position error %.3g (extent %.3g) at %s, rotation %.3g rad\n", pos.max,
              scale * extent.diagonal, pos.max_at.c_str(), angle.max);
  EXPECT_LE(pos.max, kTextRel * scale * extent.diagonal) << pos.Summary();
  EXPECT_LE(angle.max, kTextAngleRad) << angle.Summary();
}

TEST(AcclaimReadback, DemoAndConvertAmcHoldTheWalk) {
  const TempDirGuard dir("readback_acclaim");
  const fs::path bvh = dir.path / "walk.bvh";
  ASSERT_EQ(RunMocap("demo " + ShellQuote(bvh)).code, 0);
  ASSERT_EQ(RunMocap("demo " + ShellQuote(dir.path / "demo.amc")).code, 0);
  Diagnostics d;
  const Motion walk = *demo::GenerateDemoWalk({}, d);
  const FrameRate rate = FrameRate::Rational(30, 1);
  {
    SCOPED_TRACE("demo");
    const Motion written = LoadAmc(dir.path / "demo.amc", rate);
    ExpectSamePoses(walk, written, 1.0);
    EXPECT_DOUBLE_EQ(written.skeleton.coords.meters_per_unit, 0.01);  // the walk's centimetres, declared
  }
  for (const auto& [name, options, scale] :
       std::vector<std::tuple<std::string, std::string, double>>{{"c.amc", "", 1.0},
                                                                 {"xyz.amc", " --rotation-order XYZ", 1.0},
                                                                 {"m.amc", " --units cm --out-units m", 0.01}}) {
    SCOPED_TRACE(name);
    const CliRun run = RunMocap("convert " + ShellQuote(bvh) + " " + ShellQuote(dir.path / name) + options);
    ASSERT_EQ(run.code, 0) << run.err;
    ExpectSamePoses(walk, LoadAmc(dir.path / name, rate), scale);
  }
  EXPECT_DOUBLE_EQ(LoadAmc(dir.path / "m.amc", rate).skeleton.coords.meters_per_unit, 1.0);
  // An .asf alone holds the skeleton (with a warning that the frames are not written).
  for (const std::string& command : {std::string("demo "), "convert " + ShellQuote(bvh) + " "}) {
    SCOPED_TRACE(command);
    const fs::path asf = dir.path / "alone.asf";
    const CliRun run = RunMocap(command + ShellQuote(asf));
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_NE(run.err.find("holds only the skeleton"), std::string::npos) << run.err;
    auto skeleton = formats::LoadMotion(asf.string(), {});
    ASSERT_TRUE(skeleton.ok()) << skeleton.diagnostics.FormatAll();
    ExpectSamePoses(walk, skeleton.value->motion, 1.0, false);
  }
}

// The walk retargeted onto MakeHuman's skeleton as AMC equals the same retarget as BVH (which
// Assimp reads back in assimp_readback_test).
TEST(AcclaimReadback, RetargetAmcHoldsTheRetargetedMotion) {
  MOCAP_REQUIRE_SHARED();
  const TempDirGuard dir("readback_acclaim_retarget");
  const fs::path bvh = dir.path / "walk.bvh";
  ASSERT_EQ(RunMocap("demo " + ShellQuote(bvh)).code, 0);
  const fs::path target = SharedData() / "body_models" / "makehuman" / "default.mhskel";
  for (const char* out : {"r.bvh", "r.amc"}) {
    const CliRun run =
        RunMocap("retarget " + ShellQuote(bvh) + " --to " + ShellQuote(target) + " -o " + ShellQuote(dir.path / out));
    ASSERT_EQ(run.code, 0) << out << "\n" << run.err;
  }
  auto retargeted = formats::LoadMotion((dir.path / "r.bvh").string(), {});
  ASSERT_TRUE(retargeted.ok()) << retargeted.diagnostics.FormatAll();
  ExpectSamePoses(retargeted.value->motion, LoadAmc(dir.path / "r.amc", FrameRate::Rational(30, 1)), 1.0);
}

}  // namespace
}  // namespace mocap::test
