// SPDX-License-Identifier: MIT
#include "mocap/demo/demo_character.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "mocap/skeleton/local_to_model_job.h"
#include "mocap/skin/mesh_normals.h"
#include "mocap/skin/skin_weights.h"

namespace mocap::demo {
namespace {

// Radii (centimetres) at the start and the end of the demo skeleton's bones, by the bone's
// joint and the joint or end site it goes to ("" for an end site).
const std::map<std::pair<std::string, std::string>, std::pair<double, double>>& DemoRadii() {
  static const std::map<std::pair<std::string, std::string>, std::pair<double, double>> radii = {
      {{"Hips", "Spine"}, {11, 10}},          {{"Spine", "Spine1"}, {10, 11}},
      {{"Spine1", "Neck"}, {11, 5}},          {{"Neck", "Head"}, {3.5, 4}},
      {{"Head", ""}, {7, 7}},                 {{"Spine1", "LeftShoulder"}, {4, 4}},
      {{"LeftShoulder", "LeftArm"}, {4, 4.5}}, {{"LeftArm", "LeftForeArm"}, {4.5, 3.5}},
      {{"LeftForeArm", "LeftHand"}, {3.5, 2.5}}, {{"LeftHand", ""}, {2.5, 1.8}},
      {{"Hips", "LeftUpLeg"}, {7, 7}},        {{"LeftUpLeg", "LeftLeg"}, {7, 5}},
      {{"LeftLeg", "LeftFoot"}, {5, 3.5}},    {{"LeftFoot", "LeftToeBase"}, {3.5, 3}},
      {{"LeftToeBase", ""}, {3, 2}},
  };
  return radii;
}

std::pair<double, double> BoneRadii(const std::string& from, const std::string& to, double length) {
  std::string a = from, b = to;
  for (std::string* s : {&a, &b}) {
    if (s->rfind("Right", 0) == 0) s->replace(0, 5, "Left");  // the right side mirrors the left
  }
  const auto& table = DemoRadii();
  if (const auto it = table.find({a, b}); it != table.end()) return it->second;
  const double r = std::max(0.2 * length, 1e-3);
  return {r, r};
}

double Smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// One capsule from a to b (world rest positions), driven by `joint`, blending into `previous`
// (the joint's parent, or -1) near a and into `next` (the child joint, or -1) near b.
void AddCapsule(const Vec3& a, const Vec3& b, double ra, double rb, int32_t joint, int32_t previous, int32_t next,
                const DemoCharacterOptions& o, skin::Mesh& mesh,
                std::vector<std::vector<std::pair<uint16_t, float>>>& weights) {
  const Vec3 axis = b - a;
  const double length = axis.norm();
  if (!(length > 0)) return;
  const Vec3 d = axis / length;
  const Vec3 helper = std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u = d.cross(helper).normalized(), v = d.cross(u);
  const uint32_t first = static_cast<uint32_t>(mesh.positions.size() / 3);
  const auto add = [&](const Vec3& p) {
    for (int c = 0; c < 3; ++c) mesh.positions.push_back(static_cast<float>(p[c]));
    const double s = (p - a).dot(d) / length;  // 0 at a, 1 at b
    const double w_prev = previous >= 0 ? 0.5 * (1 - Smoothstep(s / 0.25)) : 0.0;
    const double w_next = next >= 0 ? 0.5 * Smoothstep((s - 0.75) / 0.25) : 0.0;
    std::vector<std::pair<uint16_t, float>> list = {{static_cast<uint16_t>(joint), static_cast<float>(1 - w_prev - w_next)}};
    if (w_prev > 0) list.push_back({static_cast<uint16_t>(previous), static_cast<float>(w_prev)});
    if (w_next > 0) list.push_back({static_cast<uint16_t>(next), static_cast<float>(w_next)});
    weights.push_back(std::move(list));
  };
  // Rings from the pole behind a to the pole beyond b: a quarter circle of radius ra, the
  // straight part (radius from ra to rb), a quarter circle of radius rb.
  struct Ring {
    double along, radius;
  };
  std::vector<Ring> rings;
  for (int i = 1; i <= o.cap_rings; ++i) {
    const double angle = 0.5 * M_PI * i / (o.cap_rings + 1);
    rings.push_back({-ra * std::cos(angle), ra * std::sin(angle)});
  }
  for (int i = 0; i <= o.rings; ++i) {
    const double t = static_cast<double>(i) / o.rings;
    rings.push_back({t * length, ra + t * (rb - ra)});
  }
  for (int i = o.cap_rings; i >= 1; --i) {
    const double angle = 0.5 * M_PI * i / (o.cap_rings + 1);
    rings.push_back({length + rb * std::cos(angle), rb * std::sin(angle)});
  }
  add(a - ra * d);
  for (const Ring& ring : rings) {
    for (int s = 0; s < o.segments; ++s) {
      const double phi = 2 * M_PI * s / o.segments;
      add(a + ring.along * d + ring.radius * (std::cos(phi) * u + std::sin(phi) * v));
    }
  }
  add(b + rb * d);
  const uint32_t pole_a = first, pole_b = first + 1 + static_cast<uint32_t>(rings.size() * o.segments);
  const auto at = [&](size_t ring, int s) {
    return first + 1 + static_cast<uint32_t>(ring * o.segments + static_cast<size_t>(s % o.segments));
  };
  auto& t = mesh.triangles;
  // Outward-facing: counter-clockwise seen from outside (u, v, d is right-handed).
  for (int s = 0; s < o.segments; ++s) t.insert(t.end(), {pole_a, at(0, s + 1), at(0, s)});
  for (size_t r = 0; r + 1 < rings.size(); ++r) {
    for (int s = 0; s < o.segments; ++s) {
      t.insert(t.end(), {at(r, s), at(r, s + 1), at(r + 1, s)});
      t.insert(t.end(), {at(r, s + 1), at(r + 1, s + 1), at(r + 1, s)});
    }
  }
  const size_t last = rings.size() - 1;
  for (int s = 0; s < o.segments; ++s) t.insert(t.end(), {pole_b, at(last, s), at(last, s + 1)});
}

}  // namespace

skin::SkinnedMesh MakeDemoCharacter(const Skeleton& skeleton, const DemoCharacterOptions& options) {
  skin::SkinnedMesh out;
  out.mesh.name = "demo_character";
  const std::vector<Mat4> rest = RestModelTransforms(skeleton);
  const auto origin = [&](int32_t j) -> Vec3 { return rest[static_cast<size_t>(j)].topRightCorner<3, 1>(); };
  std::vector<std::vector<std::pair<uint16_t, float>>> weights;
  for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
    const int32_t p = skeleton.parents[static_cast<size_t>(j)];
    if (p < 0) continue;
    const auto [ra, rb] = BoneRadii(skeleton.names[static_cast<size_t>(p)], skeleton.names[static_cast<size_t>(j)],
                                    (origin(j) - origin(p)).norm());
    AddCapsule(origin(p), origin(j), ra, rb, p, skeleton.parents[static_cast<size_t>(p)], j, options, out.mesh, weights);
  }
  for (const EndSite& site : skeleton.end_sites) {
    const Mat4& m = rest[static_cast<size_t>(site.parent)];
    const Vec3 tip = m.topLeftCorner<3, 3>() * site.offset + m.topRightCorner<3, 1>();
    const auto [ra, rb] = BoneRadii(skeleton.names[static_cast<size_t>(site.parent)], "", site.offset.norm());
    AddCapsule(origin(site.parent), tip, ra, rb, site.parent, skeleton.parents[static_cast<size_t>(site.parent)], -1,
               options, out.mesh, weights);
  }
  if (out.mesh.positions.empty()) return out;
  skin::ComputeVertexNormals(out.mesh);
  out.binding.influences = skin::InfluencesFromLists(weights);
  for (int32_t j = 0; j < skeleton.joint_count(); ++j) {
    out.binding.joints.push_back(j);
    out.binding.inverse_bind.push_back(rest[static_cast<size_t>(j)].inverse());
  }
  return out;
}

}  // namespace mocap::demo
