// SPDX-License-Identifier: MIT
#include "mocap/skin/skin_weights.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace mocap::skin {

std::string WeightReport::Summary() const {
  std::string s;
  const auto add = [&s](size_t n, const char* what) {
    if (n == 0) return;
    if (!s.empty()) s += ", ";
    s += std::to_string(n) + " " + what;
  };
  if (size_mismatch) s = "weight array sizes are inconsistent";
  add(vertices_truncated, "vertices truncated");
  if (vertices_truncated > 0) s += " (max dropped weight " + std::to_string(max_truncated_weight) + ")";
  add(vertices_renormalized, "vertices renormalized");
  add(vertices_without_weights, "vertices without weights");
  add(non_finite_or_negative, "non-finite or negative weights");
  add(joint_out_of_range, "joint indices out of range");
  add(duplicate_joints, "duplicate joints merged");
  add(vertices_not_normalized, "vertices not normalized");
  return s.empty() ? "weights ok" : s;
}

FixedInfluences ToFixed(const VariableInfluences& in, int k, size_t joint_count, WeightReport& report) {
  FixedInfluences out;
  out.influences_per_vertex = k;
  const size_t v_count = in.vertex_count();
  const bool sizes_ok = k >= 1 && k <= 8 && (in.offsets.empty() || in.offsets.front() == 0) &&
                        in.joints.size() == in.weights.size() &&
                        (in.offsets.empty() ? in.joints.empty() : in.offsets.back() == in.joints.size()) &&
                        std::is_sorted(in.offsets.begin(), in.offsets.end());
  if (!sizes_ok) {
    report.size_mismatch = true;
    return out;
  }
  const size_t kk = static_cast<size_t>(k);
  out.joints.assign(v_count * kk, 0);
  out.weights.assign(v_count * kk, 0.f);
  std::vector<std::pair<uint16_t, double>> row;
  for (size_t v = 0; v < v_count; ++v) {
    row.clear();
    for (uint32_t i = in.offsets[v]; i < in.offsets[v + 1]; ++i) {
      const uint16_t j = in.joints[i];
      double w = in.weights[i];
      if (!std::isfinite(w) || w < 0) {
        ++report.non_finite_or_negative;
        continue;
      }
      if (j >= joint_count) {
        ++report.joint_out_of_range;
        continue;
      }
      if (w == 0) continue;
      auto it = std::find_if(row.begin(), row.end(), [j](const auto& e) { return e.first == j; });
      if (it != row.end()) {
        ++report.duplicate_joints;
        it->second += w;
      } else {
        row.emplace_back(j, w);
      }
    }
    std::stable_sort(row.begin(), row.end(), [](const auto& a, const auto& b) {
      return a.second != b.second ? a.second > b.second : a.first < b.first;
    });
    if (row.size() > kk) {
      double dropped = 0;
      for (size_t i = kk; i < row.size(); ++i) dropped += row[i].second;
      ++report.vertices_truncated;
      report.max_truncated_weight = std::max(report.max_truncated_weight, dropped);
      row.resize(kk);
    }
    double sum = 0;
    for (const auto& e : row) sum += e.second;
    if (sum <= 0) {
      ++report.vertices_without_weights;
      continue;
    }
    if (std::abs(sum - 1.0) > 1e-6) ++report.vertices_renormalized;
    for (size_t i = 0; i < row.size(); ++i) {
      out.joints[v * kk + i] = row[i].first;
      out.weights[v * kk + i] = static_cast<float>(row[i].second / sum);
    }
  }
  return out;
}

VariableInfluences ToVariable(const FixedInfluences& in) {
  VariableInfluences out;
  const size_t k = in.influences_per_vertex > 0 ? static_cast<size_t>(in.influences_per_vertex) : 0;
  const size_t v_count = in.vertex_count();
  out.offsets.reserve(v_count + 1);
  out.offsets.push_back(0);
  for (size_t v = 0; v < v_count && k > 0; ++v) {
    for (size_t i = 0; i < k && v * k + i < in.joints.size(); ++i) {
      const float w = in.weights[v * k + i];
      if (w == 0.f) continue;  // padding
      out.joints.push_back(in.joints[v * k + i]);
      out.weights.push_back(w);
    }
    out.offsets.push_back(static_cast<uint32_t>(out.joints.size()));
  }
  return out;
}

WeightReport ValidateWeights(const FixedInfluences& w, size_t joint_count, double tolerance) {
  WeightReport r;
  const int k = w.influences_per_vertex;
  if (k < 1 || k > 8 || w.joints.size() != w.weights.size() || w.weights.size() % static_cast<size_t>(k) != 0) {
    r.size_mismatch = true;
    return r;
  }
  const size_t kk = static_cast<size_t>(k);
  for (size_t v = 0; v < w.vertex_count(); ++v) {
    double sum = 0;
    bool bad = false;
    for (size_t i = 0; i < kk; ++i) {
      const float x = w.weights[v * kk + i];
      if (!std::isfinite(x) || x < 0) {
        ++r.non_finite_or_negative;
        bad = true;
        continue;
      }
      if (w.joints[v * kk + i] >= joint_count) ++r.joint_out_of_range;
      sum += x;
    }
    if (bad) continue;
    if (sum == 0) {
      ++r.vertices_without_weights;
    } else if (std::abs(sum - 1.0) > tolerance) {
      ++r.vertices_not_normalized;
    }
  }
  return r;
}

VariableInfluences InfluencesFromLists(std::vector<std::vector<std::pair<uint16_t, float>>>& per_vertex) {
  VariableInfluences inf;
  inf.offsets.reserve(per_vertex.size() + 1);
  inf.offsets.push_back(0);
  for (auto& list : per_vertex) {
    std::stable_sort(list.begin(), list.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    for (const auto& [j, w] : list) {
      inf.joints.push_back(j);
      inf.weights.push_back(w);
    }
    inf.offsets.push_back(static_cast<uint32_t>(inf.joints.size()));
  }
  return inf;
}

}  // namespace mocap::skin
