// SPDX-License-Identifier: MIT
// Skeleton: flat parallel arrays of joints, parents always before children.
//
// Invariants (checked by Validate()):
//  - names.size() == parents.size() == rest_local.size() == joint_count()
//  - parents[j] == -1 (a root; any number of roots) or 0 <= parents[j] < j
//  - names unique and non-empty
//  - all rest values finite, rest rotations unit length
// rest_local[j] is the joint's R_j of the model: parent_from_joint at rest (offset plus rest
// rotation). The rest pose model transform is A_j = R_0 ... R_p(j) R_j.
// End sites are tip points without a joint frame (BVH "End Site", ASF leaf-bone tips).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/skeleton/conventions.h"
#include "mocap/skeleton/coordinate_system.h"
#include "mocap/skeleton/transform.h"

namespace mocap {

struct EndSite {
  int32_t parent = -1;           // joint index
  Vec3 offset = Vec3::Zero();    // in the parent joint's frame, file units
  std::string name;              // may be empty (BVH), or the ASF leaf bone name
};

struct Skeleton {
  std::vector<std::string> names;
  std::vector<int32_t> parents;
  std::vector<Transform> rest_local;
  std::vector<EndSite> end_sites;
  CoordinateSystem coords;  // units and axes of every length and direction above

  int32_t joint_count() const { return static_cast<int32_t>(names.size()); }
  // Appends a joint; returns its index. Does not validate.
  int32_t AddJoint(std::string name, int32_t parent, const Transform& rest);
  std::optional<int32_t> FindJoint(std::string_view name) const;
  std::vector<int32_t> Children(int32_t joint) const;
  int32_t Depth(int32_t joint) const;

  // Empty string when valid, else a message naming the first violation.
  std::string Validate() const;
};

}  // namespace mocap
