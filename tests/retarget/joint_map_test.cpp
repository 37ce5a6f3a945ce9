// SPDX-License-Identifier: MIT
#include "mocap/retarget/joint_map.h"

#include <gtest/gtest.h>

#include <iostream>

#include "retarget_test_util.h"

namespace mocap::retarget {
namespace {

using test::LoadShared;

constexpr Role kCoreRoles[] = {Role::kHips,          Role::kHead,          Role::kLeftUpperArm,  Role::kLeftLowerArm,
                               Role::kLeftHand,      Role::kRightUpperArm, Role::kRightLowerArm, Role::kRightHand,
                               Role::kLeftUpperLeg,  Role::kLeftLowerLeg,  Role::kLeftFoot,      Role::kRightUpperLeg,
                               Role::kRightLowerLeg, Role::kRightFoot};

std::string Describe(const Skeleton& s, const Characterization& c) {
  std::string out = "preset=" + c.preset + " prefix=" + c.prefix + "\n";
  for (int r = 0; r < kRoleCount; ++r) {
    if (c.joint[static_cast<size_t>(r)] < 0) continue;
    out += "  " + std::string(RoleName(RoleAt(r))) + " = " + s.names[static_cast<size_t>(c.joint[static_cast<size_t>(r)])] +
           " (" + MatchSourceName(c.how[static_cast<size_t>(r)]) + ")\n";
  }
  return out;
}

struct Case {
  const char* file;
  const char* preset;
};

std::optional<Skeleton> LoadSkeleton(const std::string& file) {
  if (file == "makehuman") return test::LoadMakeHumanSkeleton();
  auto m = LoadShared(file);
  if (!m) return std::nullopt;
  return m->skeleton;
}

const Case kCases[] = {
    {"bvh/cmu_cgspeed/01_01.bvh", "cmu_cgspeed_bvh"},
    {"asf_amc/cmu/01_01.amc", "cmu_asf"},
    {"bvh/mixamo/test_freebvh.bvh", "mixamo"},
    {"makehuman", "makehuman_default"},
    {"bvh/makehuman/tpose.bvh", "makehuman_default"},
    {"bvh/makehuman/walk1.bvh", "makehuman_bvh75"},
    {"bvh/bandai_namco/dataset-1_bow_masculinity_001.bvh", "bandai_namco"},
    {"gltf/CesiumMan/CesiumMan.glb", "gltf_cesium_man"},
    {"gltf/RiggedFigure/RiggedFigure.glb", "gltf_rigged_figure"},
};

TEST(Characterize, PresetsCoverEverySharedHumanoid) {
  MOCAP_REQUIRE_SHARED();
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.file);
    auto s = LoadSkeleton(c.file);
    ASSERT_TRUE(s);
    const Characterization ch = Characterize(*s);
    std::cout << c.file << ": " << Describe(*s, ch);
    EXPECT_EQ(ch.preset, c.preset);
    for (Role r : kCoreRoles) EXPECT_TRUE(ch.Has(r)) << RoleName(r);
    for (Role r : kCoreRoles) EXPECT_EQ(ch.how[static_cast<size_t>(r)], MatchSource::kPreset) << RoleName(r);
  }
}

TEST(Characterize, AutoMatchingAgreesWithPresetsOnCoreRoles) {
  MOCAP_REQUIRE_SHARED();
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.file);
    auto s = LoadSkeleton(c.file);
    ASSERT_TRUE(s);
    const Characterization preset = Characterize(*s);
    CharacterizeOptions no_presets;
    no_presets.use_presets = false;
    const Characterization autom = Characterize(*s, {}, no_presets);
    EXPECT_TRUE(autom.preset.empty());
    std::cout << c.file << " (auto): " << Describe(*s, autom);
    for (Role r : kCoreRoles) {
      EXPECT_EQ(autom[r], preset[r]) << RoleName(r);
      if (autom.Has(r)) {
        EXPECT_EQ(autom.how[static_cast<size_t>(r)], MatchSource::kAuto);
      }
    }
  }
}

}  // namespace
}  // namespace mocap::retarget
