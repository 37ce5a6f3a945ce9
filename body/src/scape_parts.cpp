// SPDX-License-Identifier: MIT
// Merging dominant-joint parts into part-driving joints (scape_training.h).
#include <algorithm>

#include "mocap/body/scape_training.h"

namespace mocap::body {

std::vector<int32_t> MakeHumanPartJoints(const Skeleton& skeleton) {
  static const char* const kCentre[] = {"root", "spine05", "spine03", "spine01", "neck01", "head"};
  static const char* const kSide[] = {"clavicle", "upperarm01", "lowerarm01", "wrist", "upperleg01", "lowerleg01",
                                      "foot"};
  std::vector<int32_t> joints;
  for (const char* name : kCentre) {
    if (auto j = skeleton.FindJoint(name)) joints.push_back(*j);
  }
  for (const char* side : {".L", ".R"}) {
    for (const char* name : kSide) {
      if (auto j = skeleton.FindJoint(std::string(name) + side)) joints.push_back(*j);
    }
  }
  std::sort(joints.begin(), joints.end());
  return joints;
}

namespace {

// The regression joints of each merged part (see scape_training.h), from the parts' driving joints.
void AssignRegressionJoints(const Skeleton& skeleton, std::vector<ScapePart>& parts) {
  std::vector<int32_t> part_of_joint(static_cast<size_t>(skeleton.joint_count()), -1);
  for (size_t p = 0; p < parts.size(); ++p) part_of_joint[static_cast<size_t>(parts[p].driving_joint)] = int32_t(p);
  auto parent_part = [&](int32_t j) {
    for (j = skeleton.parents[static_cast<size_t>(j)]; j >= 0; j = skeleton.parents[static_cast<size_t>(j)]) {
      if (part_of_joint[static_cast<size_t>(j)] >= 0) return part_of_joint[static_cast<size_t>(j)];
    }
    return -1;
  };
  std::vector<std::vector<int32_t>> children(parts.size());
  for (size_t p = 0; p < parts.size(); ++p) {
    const int32_t up = parent_part(parts[p].driving_joint);
    if (up >= 0) children[static_cast<size_t>(up)].push_back(parts[p].driving_joint);
  }
  for (size_t p = 0; p < parts.size(); ++p) {
    ScapePart& part = parts[p];
    const std::vector<int32_t>& below = children[p];
    const int32_t up = parent_part(part.driving_joint);
    if (skeleton.parents[static_cast<size_t>(part.driving_joint)] < 0) {
      part.regression_joints = {below.empty() ? -1 : below[0], below.size() < 2 ? -1 : below[1]};
    } else if (!below.empty()) {
      part.regression_joints = {part.driving_joint, below[0]};
    } else {
      part.regression_joints = {part.driving_joint, up < 0 ? -1 : parts[static_cast<size_t>(up)].driving_joint};
    }
  }
}

}  // namespace

std::string MergeScapeParts(ScapeModel& model, std::span<const int32_t> driving_joints) {
  const Skeleton& sk = model.skeleton;
  std::vector<uint8_t> drives(static_cast<size_t>(sk.joint_count()), 0);
  for (int32_t j : driving_joints) {
    if (j < 0 || j >= sk.joint_count()) return "part-driving joint " + std::to_string(j) + " is not in the skeleton";
    drives[static_cast<size_t>(j)] = 1;
  }
  // The merged part's driving joint of each old part.
  std::vector<int32_t> target(model.parts.size(), -1);
  std::vector<uint8_t> used(drives.size(), 0);
  for (size_t p = 0; p < model.parts.size(); ++p) {
    int32_t j = model.parts[p].driving_joint;
    while (j >= 0 && !drives[static_cast<size_t>(j)]) j = sk.parents[static_cast<size_t>(j)];
    if (j < 0) return "part '" + model.parts[p].name + "': no part-driving joint at or above its joint";
    target[p] = j;
  }
  for (uint32_t p : model.triangle_parts) used[static_cast<size_t>(target[p])] = 1;
  std::vector<ScapePart> parts;
  std::vector<uint32_t> new_index(drives.size(), 0);
  for (int32_t j = 0; j < sk.joint_count(); ++j) {
    if (!used[static_cast<size_t>(j)]) continue;
    new_index[static_cast<size_t>(j)] = static_cast<uint32_t>(parts.size());
    parts.push_back({sk.names[static_cast<size_t>(j)], j, {-1, -1}});
  }
  AssignRegressionJoints(sk, parts);
  for (uint32_t& p : model.triangle_parts) p = new_index[static_cast<size_t>(target[p])];
  model.parts = std::move(parts);
  return {};
}

}  // namespace mocap::body
