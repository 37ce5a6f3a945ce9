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

// Runs `check` on the skeleton of every case (a failed load fails the case).
template <class Check>
void ForEachCase(Check check) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.file);
    auto s = LoadSkeleton(c.file);
    ASSERT_TRUE(s);
    check(c, *s);
  }
}

TEST(Characterize, PresetsCoverEverySharedHumanoid) {
  MOCAP_REQUIRE_SHARED();
  ForEachCase([](const Case& c, const Skeleton& s) {
    const Characterization ch = Characterize(s);
    std::cout << c.file << ": " << Describe(s, ch);
    EXPECT_EQ(ch.preset, c.preset);
    for (Role r : kCoreRoles) EXPECT_TRUE(ch.Has(r)) << RoleName(r);
    for (Role r : kCoreRoles) EXPECT_EQ(ch.how[static_cast<size_t>(r)], MatchSource::kPreset) << RoleName(r);
  });
}

TEST(Characterize, AutoMatchingAgreesWithPresetsOnCoreRoles) {
  MOCAP_REQUIRE_SHARED();
  ForEachCase([](const Case& c, const Skeleton& s) {
    const Characterization preset = Characterize(s);
    CharacterizeOptions no_presets;
    no_presets.use_presets = false;
    const Characterization autom = Characterize(s, {}, no_presets);
    EXPECT_TRUE(autom.preset.empty());
    std::cout << c.file << " (auto): " << Describe(s, autom);
    for (Role r : kCoreRoles) {
      EXPECT_EQ(autom[r], preset[r]) << RoleName(r);
      if (autom.Has(r)) {
        EXPECT_EQ(autom.how[static_cast<size_t>(r)], MatchSource::kAuto);
      }
    }
  });
}

}  // namespace
}  // namespace mocap::retarget

namespace mocap::retarget {
namespace {

TEST(ParseUserMap, ReadsRolesAndJointPairs) {
  MapError e;
  const auto m = ParseUserMap(R"({"source": {"left_hand": "LeftFingerBase", "left_toes": null},
                                   "target": {"hips": "mixamorig:Hips"},
                                   "joints": {"Neck1": "mixamorig:Neck"}})",
                              e);
  ASSERT_TRUE(m) << e.message;
  ASSERT_EQ(m->source_roles.size(), 2u);
  EXPECT_EQ(m->source_roles[0].first, Role::kLeftHand);
  EXPECT_EQ(*m->source_roles[0].second, "LeftFingerBase");
  EXPECT_FALSE(m->source_roles[1].second);
  ASSERT_EQ(m->joints.size(), 1u);
  EXPECT_EQ(m->joints[0].first, "Neck1");
}

TEST(ParseUserMap, ReportsJsonPointerOfBadEntries) {
  MapError e;
  EXPECT_FALSE(ParseUserMap(R"({"source": {"left_elbow": "X"}})", e));
  EXPECT_EQ(e.json_pointer, "/source/left_elbow");
  EXPECT_FALSE(ParseUserMap(R"({"target": {"hips": 3}})", e));
  EXPECT_EQ(e.json_pointer, "/target/hips");
  EXPECT_FALSE(ParseUserMap(R"({"bones": {}})", e));
  EXPECT_EQ(e.json_pointer, "/bones");
  EXPECT_FALSE(ParseUserMap(R"({"source": {"hips": "a"},)", e));
  EXPECT_TRUE(e.json_pointer.empty());
  EXPECT_GT(e.byte_offset, 0u);
}

TEST(ParseUserMap, EscapesPointersAndLocatesSyntaxErrorsAtTheirByte) {
  MapError e;
  EXPECT_FALSE(ParseUserMap(R"({"joints": {"rig/a~b": 7}})", e));
  EXPECT_EQ(e.json_pointer, "/joints/rig~1a~0b");
  EXPECT_FALSE(e.syntax);
  const std::string text = R"({"joints": {"a": "b" "c": "d"}})";
  EXPECT_FALSE(ParseUserMap(text, e));
  EXPECT_TRUE(e.syntax);
  EXPECT_EQ(e.byte_offset, text.find("\"c\"") + 2);  // the end of the string that should follow a comma
  EXPECT_FALSE(ParseUserMap("", e));
  EXPECT_TRUE(e.syntax);
  EXPECT_EQ(e.byte_offset, 0u);
  EXPECT_FALSE(ParseUserMap("[1]", e));
  EXPECT_FALSE(e.syntax);
  EXPECT_EQ(e.json_pointer, "");
}

TEST(ParseNamePairs, ReadsPlainPairsJointMapAndRetargetMaps) {
  Diagnostics d;
  auto plain = ParseNamePairs(R"({"Hips": "hip", "Spine": "abdomen"})", "m.json", d);
  ASSERT_TRUE(plain) << d.FormatAll();
  ASSERT_EQ(plain->size(), 2u);
  EXPECT_EQ((*plain)[1], (std::pair<std::string, std::string>("Spine", "abdomen")));  // file order
  auto nested = ParseNamePairs(R"({"joint_map": {"Hips": "hip"}})", "m.json", d);
  ASSERT_TRUE(nested);
  ASSERT_EQ(nested->size(), 1u);
  EXPECT_EQ(nested->front().second, "hip");
  EXPECT_TRUE(d.empty());
  auto user = ParseNamePairs(R"({"source": {"hips": "Hips"}, "joints": {"Neck1": "neck"}})", "m.json", d);
  ASSERT_TRUE(user);
  ASSERT_EQ(user->size(), 1u);
  EXPECT_EQ(user->front().first, "Neck1");
  ASSERT_EQ(d.warning_count(), 1u);  // the roles are not used
  EXPECT_EQ(d.items()[0].where.json_pointer, "/source");
}

TEST(ParseNamePairs, RefusesNullsNonStringsAndBadRetargetMapsWithLocations) {
  const struct {
    const char* text;
    const char* pointer;
  } cases[] = {
      {R"({"Hips": 3})", "/Hips"},
      {R"({"joint_map": {"Hips": null}})", "/joint_map/Hips"},
      {R"({"joints": {"a/b": null}})", "/joints/a~1b"},
      {R"({"joints": {"a": "b"}, "bones": {}})", "/bones"},
      {R"({"joint_map": []})", "/joint_map"},
  };
  for (const auto& c : cases) {
    Diagnostics d;
    EXPECT_FALSE(ParseNamePairs(c.text, "m.json", d)) << c.text;
    ASSERT_EQ(d.error_count(), 1u) << c.text;
    EXPECT_EQ(d.items().back().code, DiagCode::kRetargetMapping);
    EXPECT_EQ(d.items().back().where.json_pointer, c.pointer) << c.text;
  }
  Diagnostics d;
  EXPECT_FALSE(ParseNamePairs(R"({"Hips": "a",})", "m.json", d));
  ASSERT_TRUE(d.HasErrors());
  EXPECT_TRUE(d.items().back().where.has_byte_offset);
  EXPECT_EQ(d.items().back().where.byte_offset, 13u);  // the closing brace after the trailing comma
  EXPECT_EQ(d.items().back().where.line, 1u);
  EXPECT_EQ(d.items().back().where.column, 14u);
}

TEST(BuildJointMap, UserMapOverridesPresetsAndNames) {
  MOCAP_REQUIRE_SHARED();
  auto cmu = test::LoadShared("bvh/cmu_cgspeed/01_01.bvh");
  auto mix = test::LoadShared("bvh/mixamo/test_freebvh.bvh");
  ASSERT_TRUE(cmu && mix);
  MapError e;
  const auto user = ParseUserMap(R"({"source": {"left_hand": "LeftFingerBase", "right_toes": null},
                                      "joints": {"Neck1": "Neck", "RightToeBase": null}})",
                                 e);
  ASSERT_TRUE(user) << e.message;
  JointMapOptions options;
  options.user = &*user;
  const JointMap m = BuildJointMap(cmu->skeleton, mix->skeleton, options);
  EXPECT_EQ(cmu->skeleton.names[static_cast<size_t>(m.source[Role::kLeftHand])], "LeftFingerBase");
  EXPECT_EQ(m.source.how[static_cast<size_t>(Role::kLeftHand)], MatchSource::kUser);
  EXPECT_FALSE(m.source.Has(Role::kRightToes));
  // The explicit pair wins over the neck role: target Neck is driven by source Neck1.
  const JointPair* p = m.ForTarget(*mix->skeleton.FindJoint("mixamorig:Neck"));
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(cmu->skeleton.names[static_cast<size_t>(p->source)], "Neck1");
  EXPECT_TRUE(m.unknown_names.empty());
  // The right toe role is cleared and the null pair stops name matching: the target toe rests.
  const int32_t rtoe = *mix->skeleton.FindJoint("mixamorig:RightToeBase");
  EXPECT_EQ(m.ForTarget(rtoe), nullptr);
  const std::string report = MappingReportJson(m, cmu->skeleton, mix->skeleton);
  EXPECT_NE(report.find("\"unmapped_target\""), std::string::npos);
  EXPECT_NE(report.find("\"user\""), std::string::npos);
}

}  // namespace
}  // namespace mocap::retarget
