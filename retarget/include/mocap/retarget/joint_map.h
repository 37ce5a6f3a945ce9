// SPDX-License-Identifier: MIT
// Humanoid characterization of a skeleton (which joint plays which role) and the joint map
// between a source and a target skeleton.
//
// Characterize() fills roles in three layers, later ones overriding earlier ones:
//  1. a preset: the best-covering table of known joint names (CMU ASF, cgspeed CMU BVH,
//     Mixamo with or without its "mixamorig:" namespace, MakeHuman default.mhskel (163 bones)
//     and its 75-joint BVH rig, Bandai-Namco, the Khronos CesiumMan and RiggedFigure samples);
//  2. automatic matching for roles the preset left empty (or all roles when no preset fits):
//     side tokens (Left/Right, L/R, _l/_r, .L/.R, a leading l/r before a known word), name
//     keywords, namespace prefixes ("rig:", "Armature|") and chain structure (a role's joint
//     must descend from its chain parent's joint; gaps in a limb chain are filled from the
//     single-child chain below);
//  3. the user's map (JSON, see ParseUserMap), which overrides everything.
// BuildJointMap() pairs the two characterizations role by role, then pairs remaining joints
// whose names agree (after prefix removal), then applies the user's explicit joint pairs.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mocap/base/diagnostics.h"
#include "mocap/retarget/humanoid_roles.h"
#include "mocap/skeleton/skeleton.h"

namespace mocap::retarget {

enum class MatchSource : uint8_t { kNone, kPreset, kAuto, kUser, kName };
const char* MatchSourceName(MatchSource source);  // "none", "preset", "auto", "user", "name"

struct Characterization {
  std::array<int32_t, kRoleCount> joint;        // role -> joint index, -1 = unmapped
  std::array<MatchSource, kRoleCount> how;      // how each role was filled
  std::string preset;                           // preset used ("" = none fitted)
  std::string prefix;                           // namespace prefix removed before matching
  Characterization() { joint.fill(-1); how.fill(MatchSource::kNone); }
  bool Has(Role role) const { return joint[static_cast<int>(role)] >= 0; }
  int32_t operator[](Role role) const { return joint[static_cast<int>(role)]; }
};

// Role assignments given by the user for one skeleton: role -> joint name, or nullopt to
// clear the role.
using RoleOverrides = std::vector<std::pair<Role, std::optional<std::string>>>;

// A parsed user map file:
//   { "source": { "<role>": "<joint>" | null, ... },
//     "target": { "<role>": "<joint>" | null, ... },
//     "joints": { "<source joint>": "<target joint>" | null, ... } }
// All members optional. "joints" adds explicit pairs (null drops any pairing of that source
// joint, including the name match a cleared role would otherwise still get). Role names are
// those of RoleName().
struct UserMap {
  RoleOverrides source_roles, target_roles;
  std::vector<std::pair<std::string, std::optional<std::string>>> joints;
};

struct MapError {
  std::string json_pointer;  // e.g. "/source/left_hand"; "" for a syntax error
  uint64_t byte_offset = 0;  // for syntax errors (0-based)
  uint32_t line = 0, column = 0;  // for syntax errors too (1-based, the column in bytes)
  bool syntax = false;       // a syntax error: located by byte_offset, not by json_pointer
  std::string message;
};

// Parses a user map; on error returns nullopt and fills `error`.
std::optional<UserMap> ParseUserMap(std::string_view json_text, MapError& error);
// The same, reporting the error in `diagnostics` (kRetargetMapping) located in `file_name`: at
// the JSON pointer of the bad entry, or at the byte offset of a syntax error.
std::optional<UserMap> ParseUserMap(std::string_view json_text, const std::string& file_name, Diagnostics& diagnostics);

// Name pairs (name in A -> name in B) for matching the joints of two motions by name (mocap diff
// --map): a user map's "joints" (its roles are not used: a warning says so), an object under
// "joint_map", or a plain object of pairs. Errors are located as ParseUserMap's.
std::optional<std::vector<std::pair<std::string, std::string>>> ParseNamePairs(std::string_view json_text,
                                                                              const std::string& file_name,
                                                                              Diagnostics& diagnostics);

struct CharacterizeOptions {
  bool use_presets = true;
  bool use_auto = true;
};

// Problems are not errors: a name in `overrides` that is not a joint is recorded in `unknown`.
Characterization Characterize(const Skeleton& skeleton, const RoleOverrides& overrides = {},
                              const CharacterizeOptions& options = {}, std::vector<std::string>* unknown = nullptr);

// Names of the built-in presets.
std::vector<std::string> PresetNames();

// One source joint driving one target joint.
struct JointPair {
  int32_t source = -1;
  int32_t target = -1;
  std::optional<Role> role;   // empty for name-matched or user joint pairs
  MatchSource source_how = MatchSource::kNone, target_how = MatchSource::kNone;
};

struct JointMap {
  Characterization source, target;
  std::vector<JointPair> pairs;               // sorted by target joint
  std::vector<int32_t> unmapped_source;       // source joints that drive nothing
  std::vector<int32_t> unmapped_target;       // target joints kept at rest rotation
  std::vector<std::string> unknown_names;     // user-map names that are not joints
  // Target joint index -> index into pairs, or -1.
  std::vector<int32_t> pair_of_target;
  const JointPair* ForTarget(int32_t target_joint) const {
    const int32_t k = pair_of_target[static_cast<size_t>(target_joint)];
    return k < 0 ? nullptr : &pairs[static_cast<size_t>(k)];
  }
};

struct JointMapOptions {
  CharacterizeOptions characterize;
  bool match_names = true;   // pair leftover joints with equal names
  const UserMap* user = nullptr;
};

JointMap BuildJointMap(const Skeleton& source, const Skeleton& target, const JointMapOptions& options = {});

// A built map's problems (kRetargetMapping, no location): a warning per user-map name that is
// not a joint, an error when no target joint could be mapped.
Diagnostics MapDiagnostics(const JointMap& map);

// The mapping report as JSON text (pretty-printed): per role the source and target joint and
// how each was matched, extra pairs, unmapped joints on both sides, presets used.
std::string MappingReportJson(const JointMap& map, const Skeleton& source, const Skeleton& target);

}  // namespace mocap::retarget
