// SPDX-License-Identifier: MIT
// ASF/AMC forward kinematics against the independent oracles, and the CMU 01_01 cross-check
// against the cgspeed BVH conversion of the same take.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "mocap/formats/asf_amc.h"
#include "mocap/formats/motion_io.h"
#include "mocap/skeleton/local_to_model_job.h"
#include "test_data.h"
#include "test_math.h"

namespace mocap::formats {
namespace {

// The oracles are float64 (AMCParser); our reader is float64 too: 1e-6 units is the agreed bar
// (CMU bodies are about 35 units tall, so this is ~3e-8 relative).
constexpr double kOracleTol = 1e-6;
// cgspeed's BVH stores 4 decimals; the oracle README measured 1.0e-4 with the three segments zeroed.
constexpr double kCgspeedTol = 2e-4;

// End point of every joint, by name: a joint's origin for "root"; for a bone, the origin of its
// first child joint, or its end site (named after the bone) for a leaf.
std::map<std::string, Vec3> EndPoints(const Motion& m, int64_t frame) {
  std::vector<Vec3> joints, sites;
  FramePositions(m.skeleton, m.clip, frame, joints, sites);
  std::map<std::string, Vec3> out;
  out["root"] = joints[0];
  for (int32_t j = 1; j < m.skeleton.joint_count(); ++j) {
    const auto children = m.skeleton.Children(j);
    if (!children.empty()) out[m.skeleton.names[static_cast<size_t>(j)]] = joints[static_cast<size_t>(children[0])];
  }
  for (size_t e = 0; e < m.skeleton.end_sites.size(); ++e) out[m.skeleton.end_sites[e].name] = sites[e];
  return out;
}

struct OraclePair {
  std::filesystem::path json;
  nlohmann::json oracle;
};

std::vector<OraclePair> AllOracles() {
  std::vector<OraclePair> out;
  for (const auto& p : test::FilesWithExtension(test::SharedOracles() / "asf_amc", ".json")) {
    auto j = nlohmann::json::parse(test::ReadText(p), nullptr, false);
    if (j.is_discarded() || !j.contains("data") || !j.contains("asf")) continue;
    out.push_back({p, std::move(j)});
  }
  return out;
}

TEST(AsfAmcOracle, EveryPairMatchesItsOracle) {
  MOCAP_REQUIRE_SHARED();
  const auto oracles = AllOracles();
  ASSERT_GE(oracles.size(), 4u) << "expected the CMU and endorphin oracles";
  for (const auto& [path, oracle] : oracles) {
    SCOPED_TRACE(path.string());
    LoadOptions options;
    options.skeleton_path = (test::SharedData() / oracle["asf"].get<std::string>()).string();
    auto loaded = LoadMotion((test::SharedData() / oracle["data"].get<std::string>()).string(), options);
    ASSERT_TRUE(loaded.ok()) << loaded.diagnostics.FormatAll();
    const Motion& m = loaded.value->motion;
    EXPECT_EQ(m.clip.frame_count, oracle["frame_count"].get<int64_t>());
    // Joint order: root + ASF bones in ASF order, with the oracle's parents.
    const auto& names = oracle["joints"];
    ASSERT_EQ(static_cast<size_t>(m.skeleton.joint_count()), names.size());
    for (size_t j = 0; j < names.size(); ++j) {
      EXPECT_EQ(m.skeleton.names[j], names[j].get<std::string>());
      const auto& parent = oracle["parents"][j];
      if (parent.is_null()) {
        EXPECT_EQ(m.skeleton.parents[j], -1);
      } else {
        ASSERT_GE(m.skeleton.parents[j], 0);
        EXPECT_EQ(m.skeleton.names[static_cast<size_t>(m.skeleton.parents[j])], parent.get<std::string>());
      }
    }
    test::ErrorStats stats;
    const auto& frames = oracle["frames"];
    for (size_t k = 0; k < frames.size(); ++k) {
      const int64_t f = frames[k].get<int64_t>();
      const auto ends = EndPoints(m, f);
      for (size_t j = 0; j < names.size(); ++j) {
        const auto& expected = oracle["positions"][k][j];
        const auto it = ends.find(names[j].get<std::string>());
        ASSERT_NE(it, ends.end()) << names[j];
        const Vec3 e(expected[0].get<double>(), expected[1].get<double>(), expected[2].get<double>());
        stats.Add((it->second - e).norm(), "frame " + std::to_string(f) + " " + names[j].get<std::string>());
      }
    }
    std::printf("[oracle] %s: %s\n", oracle["data"].get<std::string>().c_str(), stats.Summary().c_str());
    std::printf("[oracle] %s max error %.3e\n", oracle["data"].get<std::string>().c_str(), stats.max);
    EXPECT_LE(stats.max, kOracleTol) << stats.Summary();
  }
}

// ASF bone -> cgspeed BVH joint of the same role (a BVH joint sits at the START of that bone).
// cgspeed renames the CMU bones; the map below is structural (same chain positions).
const std::map<std::string, std::string>& CgspeedNames() {
  static const std::map<std::string, std::string> kMap = {
      {"root", "Hips"},          {"lhipjoint", "LHipJoint"},   {"lfemur", "LeftUpLeg"},
      {"ltibia", "LeftLeg"},     {"lfoot", "LeftFoot"},        {"ltoes", "LeftToeBase"},
      {"rhipjoint", "RHipJoint"}, {"rfemur", "RightUpLeg"},    {"rtibia", "RightLeg"},
      {"rfoot", "RightFoot"},    {"rtoes", "RightToeBase"},    {"lowerback", "LowerBack"},
      {"upperback", "Spine"},    {"thorax", "Spine1"},         {"lowerneck", "Neck"},
      {"upperneck", "Neck1"},    {"head", "Head"},             {"lclavicle", "LeftShoulder"},
      {"lhumerus", "LeftArm"},   {"lradius", "LeftForeArm"},   {"lwrist", "LeftHand"},
      {"lhand", "LeftFingerBase"}, {"lfingers", "LFingers"}, {"lthumb", "LThumb"},
      {"rclavicle", "RightShoulder"}, {"rhumerus", "RightArm"}, {"rradius", "RightForeArm"},
      {"rwrist", "RightHand"},   {"rhand", "RightFingerBase"}, {"rfingers", "RFingers"},
      {"rthumb", "RThumb"},
  };
  return kMap;
}

TEST(AsfAmcOracle, Cmu0101AgreesWithCgspeedBvh) {
  MOCAP_REQUIRE_SHARED();
  const auto bvh_path = test::SharedData() / "bvh" / "cmu_cgspeed" / "01_01.bvh";
  ASSERT_TRUE(std::filesystem::exists(bvh_path));
  // The cgspeed conversion drops three segments (the children of thorax, lwrist and rwrist
  // start where those bones start): zero those three lengths in the ASF before comparing.
  std::string asf_text = test::ReadText(test::SharedData() / "asf_amc" / "cmu" / "01.asf");
  auto asf = ParseAsf(asf_text, "01.asf", {});
  ASSERT_TRUE(asf.ok()) << asf.diagnostics.FormatAll();
  for (const char* dropped : {"thorax", "lwrist", "rwrist"}) {
    const auto b = asf.value->FindBone(dropped);
    ASSERT_TRUE(b.has_value()) << dropped;
    asf.value->bones[static_cast<size_t>(*b)].length = 0.0;
  }
  const std::string amc_text = test::ReadText(test::SharedData() / "asf_amc" / "cmu" / "01_01.amc");
  auto amc = ParseAmc(amc_text, "01_01.amc", *asf.value, {});
  ASSERT_TRUE(amc.ok()) << amc.diagnostics.FormatAll();
  auto acclaim = ToCanonical(*asf.value, &*amc.value, FrameRate::Rational(120, 1));
  ASSERT_TRUE(acclaim.ok()) << acclaim.diagnostics.FormatAll();
  auto bvh = LoadMotion(bvh_path.string(), {});
  ASSERT_TRUE(bvh.ok()) << bvh.diagnostics.FormatAll();
  const Motion& a = *acclaim.value;
  const Motion& b = bvh.value->motion;
  ASSERT_EQ(b.clip.frame_count, a.clip.frame_count + 1) << "BVH row 0 is the converter's reference pose";
  // Every ASF joint (bone start) has its BVH counterpart; the map covers the whole skeleton.
  std::vector<std::pair<int32_t, int32_t>> pairs;
  for (int32_t j = 0; j < a.skeleton.joint_count(); ++j) {
    const auto it = CgspeedNames().find(a.skeleton.names[static_cast<size_t>(j)]);
    ASSERT_NE(it, CgspeedNames().end()) << a.skeleton.names[static_cast<size_t>(j)];
    const auto bj = b.skeleton.FindJoint(it->second);
    ASSERT_TRUE(bj.has_value()) << it->second;
    pairs.emplace_back(j, *bj);
  }
  test::ErrorStats stats, raw_stats;
  std::vector<Vec3> aj, as, bj, bs;
  for (int64_t k = 0; k < a.clip.frame_count; ++k) {
    FramePositions(a.skeleton, a.clip, k, aj, as);
    FramePositions(b.skeleton, b.clip, k + 1, bj, bs);
    for (const auto& [ja, jb] : pairs) {
      stats.Add((aj[static_cast<size_t>(ja)] - bj[static_cast<size_t>(jb)]).norm(),
                "frame " + std::to_string(k) + " " + a.skeleton.names[static_cast<size_t>(ja)]);
    }
  }
  std::printf("[cgspeed] 01_01 amc vs bvh (3 segments zeroed): %s\n", stats.Summary().c_str());
  EXPECT_LE(stats.max, kCgspeedTol) << stats.Summary();
  // The same in metres, after both are written to .glb: the ASF declares its unit, the BVH is
  // given it (--units); the tolerance scales with the unit (plus float32 storage).
  const double mpu = a.skeleton.coords.meters_per_unit;
  EXPECT_NEAR(mpu, 0.0254 / 0.45, 1e-15);
  Motion b_in_cmu = b;
  b_in_cmu.skeleton.coords.meters_per_unit = mpu;
  b_in_cmu.skeleton.coords.unit_origin = Origin::kOption;
  const auto dir = test::TempDir("cgspeed_glb");
  ASSERT_FALSE(SaveMotion((dir / "a.glb").string(), a, {}).HasErrors());
  ASSERT_FALSE(SaveMotion((dir / "b.glb").string(), b_in_cmu, {}).HasErrors());
  auto ag = LoadMotion((dir / "a.glb").string(), {});
  auto bg = LoadMotion((dir / "b.glb").string(), {});
  ASSERT_TRUE(ag.ok() && bg.ok());
  ASSERT_EQ(bg.value->motion.clip.frame_count, ag.value->motion.clip.frame_count + 1);
  test::ErrorStats metres;
  for (int64_t k = 0; k < ag.value->motion.clip.frame_count; k += 10) {
    FramePositions(ag.value->motion.skeleton, ag.value->motion.clip, k, aj, as);
    FramePositions(bg.value->motion.skeleton, bg.value->motion.clip, k + 1, bj, bs);
    for (const auto& [ja, jb] : pairs) {
      metres.Add((aj[static_cast<size_t>(ja)] - bj[static_cast<size_t>(jb)]).norm(), a.skeleton.names[static_cast<size_t>(ja)]);
    }
  }
  std::printf("[cgspeed] 01_01 amc vs bvh, both in .glb (metres): %s\n", metres.Summary().c_str());
  EXPECT_LE(metres.max, kCgspeedTol * mpu + 1e-6) << metres.Summary();
  std::filesystem::remove_all(dir);
  // Control: with the real segment lengths the two differ by units (the check is not vacuous).
  auto full_asf = ParseAsf(asf_text, "01.asf", {});
  auto full = ToCanonical(*full_asf.value, &*amc.value, FrameRate::Rational(120, 1));
  ASSERT_TRUE(full.ok());
  double raw_max = 0;
  for (int64_t k = 0; k < a.clip.frame_count; k += 50) {
    FramePositions(full.value->skeleton, full.value->clip, k, aj, as);
    FramePositions(b.skeleton, b.clip, k + 1, bj, bs);
    for (const auto& [ja, jb] : pairs) raw_max = std::max(raw_max, (aj[static_cast<size_t>(ja)] - bj[static_cast<size_t>(jb)]).norm());
  }
  EXPECT_GT(raw_max, 1.0);
}

}  // namespace
}  // namespace mocap::formats
