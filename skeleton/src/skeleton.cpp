// SPDX-License-Identifier: MIT
#include "mocap/skeleton/skeleton.h"

#include <cmath>
#include <unordered_set>

namespace mocap {

int32_t Skeleton::AddJoint(std::string name, int32_t parent, const Transform& rest) {
  names.push_back(std::move(name));
  parents.push_back(parent);
  rest_local.push_back(rest);
  return joint_count() - 1;
}

std::optional<int32_t> Skeleton::FindJoint(std::string_view name) const {
  for (int32_t j = 0; j < joint_count(); ++j) {
    if (names[static_cast<size_t>(j)] == name) return j;
  }
  return std::nullopt;
}

std::vector<int32_t> Skeleton::Children(int32_t joint) const {
  std::vector<int32_t> out;
  for (int32_t j = joint + 1; j < joint_count(); ++j) {
    if (parents[static_cast<size_t>(j)] == joint) out.push_back(j);
  }
  return out;
}

int32_t Skeleton::Depth(int32_t joint) const {
  int32_t depth = 0;
  for (int32_t p = parents[static_cast<size_t>(joint)]; p >= 0; p = parents[static_cast<size_t>(p)]) ++depth;
  return depth;
}

std::string Skeleton::Validate() const {
  const size_t n = names.size();
  if (parents.size() != n || rest_local.size() != n) return "skeleton arrays differ in size";
  std::unordered_set<std::string_view> seen;
  for (size_t j = 0; j < n; ++j) {
    if (names[j].empty()) return "joint " + std::to_string(j) + " has an empty name";
    if (!seen.insert(names[j]).second) return "duplicate joint name '" + names[j] + "'";
    const int32_t p = parents[j];
    if (p < -1 || p >= static_cast<int32_t>(j))
      return "joint '" + names[j] + "' has parent index " + std::to_string(p) + " that does not precede it";
    const Transform& t = rest_local[j];
    if (!t.translation.allFinite() || !t.rotation.coeffs().allFinite() || !t.scale.allFinite())
      return "joint '" + names[j] + "' has a non-finite rest transform";
    if (std::abs(t.rotation.squaredNorm() - 1.0) > 1e-9) return "joint '" + names[j] + "' has a non-unit rest rotation";
  }
  for (const EndSite& e : end_sites) {
    if (e.parent < 0 || e.parent >= static_cast<int32_t>(n)) return "end site with parent index out of range";
    if (!e.offset.allFinite()) return "end site of '" + names[static_cast<size_t>(e.parent)] + "' is not finite";
  }
  return {};
}

}  // namespace mocap
