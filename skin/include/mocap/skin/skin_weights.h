// SPDX-License-Identifier: MIT
// Skin weights in two forms and one converter between them.
//  - VariableInfluences (import form, compressed rows as in ufbx): vertex v's influences are
//    joints/weights[offsets[v] .. offsets[v+1]).
//  - FixedInfluences (kernel form, as UsdSkel/ozz): exactly k influences per vertex, flat
//    arrays of #V * k, padded with weight 0.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mocap::skin {

struct VariableInfluences {
  std::vector<uint32_t> offsets;  // #V + 1, offsets[0] == 0, non-decreasing
  std::vector<uint16_t> joints;   // offsets.back() joint indices (into the skin's joint list)
  std::vector<float> weights;     // offsets.back() weights

  size_t vertex_count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
};

// Influences from per-vertex (joint, weight) lists, each ordered by decreasing weight (a stable
// sort: equal weights keep the order they were listed in, which is the order readers find them).
// Sorts the lists in place.
VariableInfluences InfluencesFromLists(std::vector<std::vector<std::pair<uint16_t, float>>>& per_vertex);

struct FixedInfluences {
  int influences_per_vertex = 4;  // k, 1..8
  std::vector<uint16_t> joints;   // #V * k
  std::vector<float> weights;     // #V * k, each vertex sums to 1 (within 1e-6)

  size_t vertex_count() const {
    return influences_per_vertex > 0 ? weights.size() / static_cast<size_t>(influences_per_vertex) : 0;
  }
};

// What a conversion or validation changed or found; nothing is fixed silently.
struct WeightReport {
  size_t vertices_truncated = 0;      // had more than k influences
  double max_truncated_weight = 0;    // largest weight sum dropped from one vertex
  size_t vertices_renormalized = 0;   // sum differed from 1 by more than 1e-6
  size_t vertices_without_weights = 0;  // sum 0: cannot be skinned
  size_t non_finite_or_negative = 0;
  size_t joint_out_of_range = 0;
  size_t duplicate_joints = 0;          // a joint listed twice for one vertex (weights summed)
  size_t vertices_not_normalized = 0;   // ValidateWeights: sum differs from 1 by more than tolerance
  bool size_mismatch = false;           // array sizes inconsistent (nothing else checked)
  bool ok() const {
    return vertices_without_weights == 0 && non_finite_or_negative == 0 && joint_out_of_range == 0 &&
           vertices_not_normalized == 0 && !size_mismatch;
  }
  std::string Summary() const;
};

// Sorts each vertex's influences by decreasing weight, keeps the k largest, pads with
// (joint 0, weight 0), renormalizes to sum 1. Invalid weights are reported and left as 0.
// Duplicate joints of one vertex are merged (summed) and counted. A vertex whose weights sum
// to 0 keeps all-zero weights and is counted in vertices_without_weights (the caller decides).
// k outside 1..8 or inconsistent sizes: size_mismatch, empty result.
FixedInfluences ToFixed(const VariableInfluences& in, int k, size_t joint_count, WeightReport& report);
VariableInfluences ToVariable(const FixedInfluences& in);

// Checks finiteness, >= 0, joint range, and sum 1 within `tolerance`.
WeightReport ValidateWeights(const FixedInfluences& w, size_t joint_count, double tolerance = 1e-6);

}  // namespace mocap::skin
