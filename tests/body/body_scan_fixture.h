// SPDX-License-Identifier: MIT
// Scans with a known answer for the registration tests: the MakeHuman body (base.obj without
// helper geometry, 13,380 vertices) reshaped by one of its targets, then resampled to a point
// cloud of about half the vertex count (area-uniform points on its triangles, shuffled), noised,
// with a hole around one hand and markers on the cloud. The reshaped body's vertices are the
// ground truth for the registered template's.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mocap/body/registration.h"
#include "mocap/formats/makehuman.h"
#include "test_data.h"

namespace mocap::body::test {

inline std::filesystem::path MakeHumanFolder() { return mocap::test::SharedData() / "body_models" / "makehuman"; }

// The body once per process (nullopt when it does not load).
inline const std::optional<formats::MakeHumanBody>& MakeHumanBodyOnce() {
  static const std::optional<formats::MakeHumanBody> body = [] {
    formats::MakeHumanOptions options;
    options.compute_normals = false;
    auto mh = formats::LoadMakeHuman(formats::MakeHumanFolderPaths(MakeHumanFolder().string()), options);
    return mh.ok() ? std::move(mh.value) : std::nullopt;
  }();
  return body;
}

inline Eigen::Vector3d At(std::span<const float> p, size_t i) { return Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]); }

// The body's kept vertices with `target` (a file of targets/) added at `weight`.
inline std::vector<float> ReshapedBody(const formats::MakeHumanBody& body, const std::string& target, double weight) {
  auto t = formats::ReadMakeHumanTarget((MakeHumanFolder() / "targets" / target).string(), body.obj_vertex_count);
  std::vector<float> full(3 * body.obj_vertex_count, 0.0f);
  const std::vector<float>& kept = body.skinned.mesh.positions;
  for (size_t k = 0; k < body.source_vertex.size(); ++k) std::copy_n(&kept[3 * k], 3, &full[3 * body.source_vertex[k]]);
  if (t.ok()) formats::ApplyMakeHumanTarget(*t.value, weight, full);
  std::vector<float> out(kept.size());
  for (size_t k = 0; k < body.source_vertex.size(); ++k) std::copy_n(&full[3 * body.source_vertex[k]], 3, &out[3 * k]);
  return out;
}

inline double Height(std::span<const float> p) {  // MakeHuman is +Y up
  float lo = INFINITY, hi = -INFINITY;
  for (size_t i = 1; i < p.size(); i += 3) {
    lo = std::min(lo, p[i]);
    hi = std::max(hi, p[i]);
  }
  return hi - lo;
}

struct ScanOptions {
  double sample_fraction = 0.5;  // points per vertex of the body
  double noise = 0.001;          // standard deviation per axis, as a fraction of the height
  double hole_radius = 0.06;     // of the height, around the centroid of the hand (the extreme +x tenth)
  size_t markers = 20;
  bool normals = true;           // the cloud carries its triangles' normals
  uint32_t seed = 1;
};

struct Scan {
  std::vector<float> truth;    // the reshaped body (template vertex order)
  std::vector<float> points;   // the cloud
  std::vector<float> normals;  // empty without ScanOptions::normals
  std::vector<MarkerPair> markers;
  Eigen::Vector3d hole_centre;
  double height = 0;
};

inline Scan MakeScan(const std::vector<float>& truth, std::span<const uint32_t> triangles, const ScanOptions& o) {
  Scan s;
  s.truth = truth;
  s.height = Height(truth);
  std::mt19937_64 random(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, o.noise * s.height);
  const size_t vertices = truth.size() / 3, faces = triangles.size() / 3;
  // The hand: the vertices within a tenth of the height of the largest x.
  double max_x = -INFINITY;
  for (size_t i = 0; i < vertices; ++i) max_x = std::max(max_x, At(truth, i).x());
  Eigen::Vector3d hand = Eigen::Vector3d::Zero();
  size_t in_hand = 0;
  for (size_t i = 0; i < vertices; ++i) {
    if (At(truth, i).x() > max_x - 0.1 * s.height) {
      hand += At(truth, i);
      ++in_hand;
    }
  }
  s.hole_centre = hand / static_cast<double>(in_hand);
  std::vector<double> cumulative_area(faces);
  double area = 0;
  for (size_t f = 0; f < faces; ++f) {
    const Eigen::Vector3d a = At(truth, triangles[3 * f]), b = At(truth, triangles[3 * f + 1]), c = At(truth, triangles[3 * f + 2]);
    area += (b - a).cross(c - a).norm();
    cumulative_area[f] = area;
  }
  // Markers: farthest-point samples of the body outside the hole, measured like a scanner's
  // landmark stickers: each is a point of the cloud at the vertex's true position with the same
  // noise as the others. (Markers snapped to the nearest surface sample instead would carry half
  // the sample spacing of error, about 0.5% of the height here, which the registration has to
  // follow along directions no data constrains, such as along the forearm next to the hole.)
  std::vector<size_t> marker_vertices;
  std::vector<double> distance(vertices, INFINITY);
  size_t next = 0;
  for (size_t l = 0; l < o.markers; ++l) {
    marker_vertices.push_back(next);
    for (size_t i = 0; i < vertices; ++i) distance[i] = std::min(distance[i], (At(truth, i) - At(truth, next)).norm());
    double far = -1;
    for (size_t i = 0; i < vertices; ++i) {
      if ((At(truth, i) - s.hole_centre).norm() < 1.5 * o.hole_radius * s.height) continue;
      if (distance[i] > far) far = distance[i], next = i;
    }
  }
  std::vector<Eigen::Vector3d> vertex_normals(vertices, Eigen::Vector3d::Zero());
  for (size_t f = 0; f < faces; ++f) {
    const uint32_t* t = &triangles[3 * f];
    const Eigen::Vector3d n = (At(truth, t[1]) - At(truth, t[0])).cross(At(truth, t[2]) - At(truth, t[0]));
    for (int c = 0; c < 3; ++c) vertex_normals[t[c]] += n;
  }
  const auto add_point = [&](const Eigen::Vector3d& p, Eigen::Vector3d n) {
    n.normalize();
    s.points.insert(s.points.end(), {float(p.x()), float(p.y()), float(p.z())});
    if (o.normals) s.normals.insert(s.normals.end(), {float(n.x()), float(n.y()), float(n.z())});
  };
  for (size_t v : marker_vertices) add_point(At(truth, v) + Eigen::Vector3d(gauss(random), gauss(random), gauss(random)), vertex_normals[v]);
  const auto count = static_cast<size_t>(o.sample_fraction * static_cast<double>(vertices));
  for (size_t k = 0; k < count; ++k) {
    const size_t f = static_cast<size_t>(std::lower_bound(cumulative_area.begin(), cumulative_area.end(), unit(random) * area) -
                                         cumulative_area.begin());
    const Eigen::Vector3d a = At(truth, triangles[3 * f]), b = At(truth, triangles[3 * f + 1]), c = At(truth, triangles[3 * f + 2]);
    double r1 = unit(random), r2 = unit(random);
    if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
    const Eigen::Vector3d p = a + r1 * (b - a) + r2 * (c - a) + Eigen::Vector3d(gauss(random), gauss(random), gauss(random));
    if ((p - s.hole_centre).norm() < o.hole_radius * s.height) continue;
    add_point(p, (b - a).cross(c - a));
  }
  // Shuffle the points (and their normals) together; the markers follow their points.
  std::vector<size_t> order(s.points.size() / 3);
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), random);
  std::vector<float> points(s.points.size()), normals(s.normals.size());
  std::vector<uint32_t> slot(order.size());
  for (size_t i = 0; i < order.size(); ++i) {
    std::copy_n(&s.points[3 * order[i]], 3, &points[3 * i]);
    if (o.normals) std::copy_n(&s.normals[3 * order[i]], 3, &normals[3 * i]);
    slot[order[i]] = static_cast<uint32_t>(i);
  }
  s.points = std::move(points);
  s.normals = std::move(normals);
  for (size_t l = 0; l < marker_vertices.size(); ++l) s.markers.push_back({static_cast<uint32_t>(marker_vertices[l]), slot[l]});
  return s;
}

// Mean |a_i - b_i| over the vertices.
inline double MeanVertexError(std::span<const float> a, std::span<const float> b) {
  double sum = 0;
  for (size_t i = 0; i < a.size() / 3; ++i) sum += (At(a, i) - At(b, i)).norm();
  return sum / static_cast<double>(a.size() / 3);
}

}  // namespace mocap::body::test
