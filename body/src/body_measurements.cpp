// SPDX-License-Identifier: MIT
#include "mocap/body/body_measurements.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

namespace mocap::body {
namespace {

using Point = Eigen::Vector2d;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

constexpr const char* kNames[kMeasurementCount] = {"height", "volume", "chest", "waist", "hips"};
constexpr double kSectionFractions[kMeasurementCount] = {0, 0, 0.72, 0.65, 0.50};

Vec3 Position(std::span<const double> positions, size_t v) {
  return {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
}

uint64_t EdgeKey(uint32_t a, uint32_t b) {
  return a < b ? (uint64_t{a} << 32) | b : (uint64_t{b} << 32) | a;
}

double Cross(const Point& o, const Point& a, const Point& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Perimeter of the convex hull (Andrew's monotone chain).
double HullPerimeter(std::vector<Point> points) {
  std::sort(points.begin(), points.end(),
            [](const Point& a, const Point& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  if (points.size() < 2) return 0;
  std::vector<Point> hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {  // lower hull
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {  // upper hull
    while (k >= lower && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  double perimeter = 0;
  for (size_t i = 0; i + 1 < k; ++i) perimeter += (hull[i + 1] - hull[i]).norm();
  return perimeter;
}

// Even-odd rule.
bool Encloses(const std::vector<Point>& loop, const Point& p) {
  bool inside = false;
  for (size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
    const Point& a = loop[i];
    const Point& b = loop[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      inside = !inside;
  }
  return inside;
}

// The closed curves of the section: each crossing point belongs to a mesh edge (computed from the
// edge's endpoints in index order, so both triangles of the edge agree) and each triangle that
// the plane crosses links two of them. Open chains (at holes of the mesh) are left out.
std::vector<std::vector<Point>> SectionLoops(std::span<const double> positions, std::span<const uint32_t> triangles,
                                             const Vec3& up, double level, const Vec3& e1, const Vec3& e2) {
  const size_t n = positions.size() / 3;
  std::vector<double> s(n);
  for (size_t v = 0; v < n; ++v) s[v] = up.dot(Position(positions, v)) - level;
  std::unordered_map<uint64_t, uint32_t> node_of_edge;
  std::vector<Point> nodes;
  std::vector<std::array<uint32_t, 2>> segments;
  auto node = [&](uint32_t a, uint32_t b) {
    if (a > b) std::swap(a, b);
    const auto [it, added] = node_of_edge.try_emplace(EdgeKey(a, b), static_cast<uint32_t>(nodes.size()));
    if (added) {
      const Vec3 x = Position(positions, a) + s[a] / (s[a] - s[b]) * (Position(positions, b) - Position(positions, a));
      nodes.emplace_back(e1.dot(x), e2.dot(x));
    }
    return it->second;
  };
  for (size_t k = 0; 3 * k + 2 < triangles.size(); ++k) {
    const uint32_t* t = &triangles[3 * k];
    uint32_t ends[2];
    int found = 0;
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = t[c], b = t[(c + 1) % 3];
      if ((s[a] >= 0) != (s[b] >= 0)) ends[found++ & 1] = node(a, b);  // zero counts as above
    }
    if (found == 2) segments.push_back({ends[0], ends[1]});
  }
  // Node -> segments (two for a closed manifold section).
  std::vector<std::vector<uint32_t>> at(nodes.size());
  for (size_t i = 0; i < segments.size(); ++i) {
    for (uint32_t e : segments[i]) at[e].push_back(static_cast<uint32_t>(i));
  }
  std::vector<uint8_t> used(segments.size(), 0);
  std::vector<std::vector<Point>> loops;
  for (size_t first = 0; first < segments.size(); ++first) {
    if (used[first]) continue;
    std::vector<Point> loop;
    const uint32_t start = segments[first][0];
    uint32_t here = start, segment = static_cast<uint32_t>(first);
    bool closed = false;
    while (true) {
      used[segment] = 1;
      loop.push_back(nodes[here]);
      here = segments[segment][0] == here ? segments[segment][1] : segments[segment][0];
      if (here == start) {
        closed = true;
        break;
      }
      const auto next = std::find_if(at[here].begin(), at[here].end(), [&](uint32_t g) { return !used[g]; });
      if (next == at[here].end()) break;
      segment = *next;
    }
    if (closed && loop.size() >= 3) loops.push_back(std::move(loop));
  }
  return loops;
}

}  // namespace

const char* MeasurementName(Measurement m) { return kNames[static_cast<size_t>(m)]; }

std::optional<Measurement> MeasurementByName(std::string_view name) {
  for (size_t i = 0; i < kMeasurementCount; ++i) {
    if (name == kNames[i]) return static_cast<Measurement>(i);
  }
  return std::nullopt;
}

std::optional<double> SectionHeightFraction(Measurement m) {
  const double f = kSectionFractions[static_cast<size_t>(m)];
  return f > 0 ? std::optional<double>(f) : std::nullopt;
}

double SectionCircumference(std::span<const double> positions, std::span<const uint32_t> triangles, const Vec3& up,
                            double height) {
  const size_t n = positions.size() / 3;
  if (n == 0) return kNaN;
  const Vec3 u = up.normalized();
  const Vec3 e1 = u.unitOrthogonal(), e2 = u.cross(e1);
  double lowest = std::numeric_limits<double>::infinity();
  Vec3 mean = Vec3::Zero();
  for (size_t v = 0; v < n; ++v) {
    lowest = std::min(lowest, u.dot(Position(positions, v)));
    mean += Position(positions, v) / static_cast<double>(n);
  }
  const Point axis(e1.dot(mean), e2.dot(mean));
  double best = kNaN;
  for (const std::vector<Point>& loop : SectionLoops(positions, triangles, u, lowest + height, e1, e2)) {
    if (!Encloses(loop, axis)) continue;
    const double perimeter = HullPerimeter(loop);
    if (!(perimeter <= best)) best = perimeter;  // NaN best: the first
  }
  return best;
}

BodyMeasurements MeasureBody(std::span<const double> positions, std::span<const uint32_t> triangles, const Vec3& up) {
  BodyMeasurements out;
  out.values.fill(kNaN);
  const size_t n = positions.size() / 3;
  if (n == 0) return out;
  const Vec3 u = up.normalized();
  double lowest = std::numeric_limits<double>::infinity(), highest = -lowest;
  Vec3 mean = Vec3::Zero();
  for (size_t v = 0; v < n; ++v) {
    const double h = u.dot(Position(positions, v));
    lowest = std::min(lowest, h);
    highest = std::max(highest, h);
    mean += Position(positions, v) / static_cast<double>(n);
  }
  const double height = highest - lowest;
  out.values[static_cast<size_t>(Measurement::kHeight)] = height;
  std::vector<uint64_t> edges;
  edges.reserve(triangles.size());
  double volume = 0;
  for (size_t k = 0; 3 * k + 2 < triangles.size(); ++k) {
    const uint32_t* t = &triangles[3 * k];
    for (int c = 0; c < 3; ++c) edges.push_back(EdgeKey(t[c], t[(c + 1) % 3]));
    const Vec3 a = Position(positions, t[0]) - mean, b = Position(positions, t[1]) - mean;
    volume += a.dot(b.cross(Position(positions, t[2]) - mean)) / 6;
  }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    out.boundary_edges += j - i == 1;
    out.nonmanifold_edges += j - i > 2;
    i = j;
  }
  if (out.closed()) out.values[static_cast<size_t>(Measurement::kVolume)] = std::abs(volume);
  for (Measurement m : {Measurement::kChest, Measurement::kWaist, Measurement::kHips}) {
    out.values[static_cast<size_t>(m)] = SectionCircumference(positions, triangles, u, *SectionHeightFraction(m) * height);
  }
  return out;
}

}  // namespace mocap::body
