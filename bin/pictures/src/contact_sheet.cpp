// SPDX-License-Identifier: MIT
#include "mocap/pictures/contact_sheet.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "canvas.h"
#include "pictures_plugin.h"

namespace mocap::pictures {
namespace {

constexpr Rgb kBone{0.15, 0.35, 0.85};
constexpr Rgb kJoint{0.85, 0.2, 0.15};
constexpr Rgb kGround{0.55, 0.55, 0.55};
constexpr Rgb kBorder{0.8, 0.8, 0.8};
constexpr Rgb kInk{0.1, 0.1, 0.1};
constexpr Rgb kName{0.35, 0.35, 0.35};

struct Projected {
  double u = 0, v = 0;  // screen units, v up
};

// The camera of a view: screen axes `right` and `up`, the viewing direction `forward`; a
// perspective camera also divides by the depth from `eye`.
struct Camera {
  Vec3 right, up, forward, eye = Vec3::Zero();
  bool perspective = false;

  // Distance along the viewing direction (larger: farther).
  double Depth(const Vec3& p) const { return (p - eye).dot(forward); }
  // The direction from the camera to `p`.
  Vec3 Ray(const Vec3& p) const { return perspective ? Vec3((p - eye).normalized()) : forward; }

  Projected Project(const Vec3& p) const {
    if (!perspective) return {p.dot(right), p.dot(up)};
    const Vec3 d = p - eye;
    const double depth = std::max(d.dot(forward), 1e-9);
    return {d.dot(right) / depth, d.dot(up) / depth};
  }
};

// `center` and `size` (the bounding box diagonal) place the perspective camera.
Camera MakeCamera(View view, const Vec3& center, double size) {
  const Vec3 x = Vec3::UnitX(), y = Vec3::UnitY(), z = Vec3::UnitZ();
  switch (view) {
    case View::kFront: return {x, y, -z};
    case View::kSide: return {-z, y, -x};
    case View::kTop: return {-x, z, -y};
    case View::kPersp: break;
  }
  // In front (+Z), to the left (+X) and above (+Y), far enough that the poses fill about a
  // 40-degree field of view.
  Camera camera;
  camera.perspective = true;
  camera.eye = center + 2.5 * std::max(size, 1e-9) * Vec3(1, 0.7, 1.2).normalized();
  camera.forward = (center - camera.eye).normalized();
  camera.right = camera.forward.cross(y).normalized();
  camera.up = camera.right.cross(camera.forward);
  return camera;
}

// The ground: the rectangle under every pose at the lowest point, wider than their extent by
// 10% of it (at least 1% of its diagonal) each way; a line in the front and side views.
std::vector<Vec3> GroundCorners(const Vec3& lo, const Vec3& hi) {
  const Vec3 pad = 0.1 * (hi - lo).cwiseMax(Vec3::Constant((hi - lo).norm() * 0.1));
  const Vec3 a = lo - pad, b = hi + pad;
  return {{a.x(), lo.y(), a.z()}, {b.x(), lo.y(), a.z()}, {b.x(), lo.y(), b.z()}, {a.x(), lo.y(), b.z()}};
}

// Screen units to the pixels of a cell: one scale and offset for every cell.
struct Framing {
  double scale = 1, u0 = 0, v0 = 0;  // pixel x = cell_x + (u - u0) * scale, y = cell_y + (v0 - v) * scale

  double X(const Projected& p, double cell_x) const { return cell_x + (p.u - u0) * scale; }
  double Y(const Projected& p, double cell_y) const { return cell_y + (v0 - p.v) * scale; }
};

Framing FrameAll(const std::vector<Projected>& points, double width, double height) {
  double umin = std::numeric_limits<double>::infinity(), vmin = umin, umax = -umin, vmax = -umin;
  for (const Projected& p : points) {
    umin = std::min(umin, p.u);
    umax = std::max(umax, p.u);
    vmin = std::min(vmin, p.v);
    vmax = std::max(vmax, p.v);
  }
  if (!(umax >= umin)) return {};
  const double du = std::max(umax - umin, 1e-12), dv = std::max(vmax - vmin, 1e-12);
  Framing f;
  f.scale = std::min(width / du, height / dv);
  f.u0 = 0.5 * (umin + umax) - 0.5 * width / f.scale;
  f.v0 = 0.5 * (vmin + vmax) + 0.5 * height / f.scale;
  return f;
}

// The mesh's triangles of one pose, farthest first, each filled in a grey from 0.35 (edge-on)
// to 0.9 (facing the camera). Degenerate triangles (no normal) are left out.
void DrawMesh(const Canvas& canvas, const SheetSpec& spec, const PoseCell& cell, const Camera& camera,
              const Framing& framing, double x0, double y0) {
  const std::vector<Vec3>& v = cell.vertices;
  std::vector<std::pair<double, size_t>> order;
  for (size_t t = 0; t + 2 < spec.triangles.size(); t += 3) {
    const uint32_t a = spec.triangles[t], b = spec.triangles[t + 1], c = spec.triangles[t + 2];
    if (a >= v.size() || b >= v.size() || c >= v.size()) continue;
    order.emplace_back(camera.Depth(v[a]) + camera.Depth(v[b]) + camera.Depth(v[c]), t);
  }
  std::sort(order.begin(), order.end(), [](const auto& p, const auto& q) { return p.first > q.first; });
  cairo_t* cr = canvas.cr();
  for (const auto& [depth, t] : order) {
    const Vec3& a = v[spec.triangles[t]];
    const Vec3& b = v[spec.triangles[t + 1]];
    const Vec3& c = v[spec.triangles[t + 2]];
    const Vec3 n = (b - a).cross(c - a);
    if (!(n.norm() > 0)) continue;
    const double facing = std::abs(n.normalized().dot(camera.Ray((a + b + c) / 3)));
    const double grey = 0.35 + 0.55 * facing;
    cairo_set_source_rgb(cr, grey, grey, grey);
    for (const Vec3* p : {&a, &b, &c}) {
      const Projected q = camera.Project(*p);
      cairo_line_to(cr, framing.X(q, x0), framing.Y(q, y0));
    }
    cairo_close_path(cr);
    // Filled and stroked thinly in the same shade: no hairline gaps between neighbours.
    cairo_fill_preserve(cr);
    cairo_set_line_width(cr, 0.5);
    cairo_stroke(cr);
  }
}

// Joint dots are smaller over a mesh, which shows the body.
double DotRadius(const SheetSpec& spec) { return spec.triangles.empty() ? 2.5 : 1.5; }

void DrawCell(const Canvas& canvas, const SheetSpec& spec, const PoseCell& cell, const Camera& camera,
              const Framing& framing, const std::vector<Projected>& ground, double x0, double y0, double margin) {
  cairo_t* cr = canvas.cr();
  const auto at = [&](const Vec3& p, double& x, double& y) {
    const Projected q = camera.Project(p);
    x = framing.X(q, x0 + margin);
    y = framing.Y(q, y0 + margin);
  };
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  canvas.SetColor(kGround);
  cairo_set_line_width(cr, 1.5);
  for (size_t i = 0; i < ground.size(); ++i) {
    const double gx = framing.X(ground[i], x0 + margin), gy = framing.Y(ground[i], y0 + margin);
    if (i == 0) {
      cairo_move_to(cr, gx, gy);
    } else {
      cairo_line_to(cr, gx, gy);
    }
  }
  cairo_close_path(cr);
  cairo_stroke(cr);
  DrawMesh(canvas, spec, cell, camera, framing, x0 + margin, y0 + margin);

  canvas.SetColor(kBone);
  cairo_set_line_width(cr, 2);
  double ax = 0, ay = 0, bx = 0, by = 0;
  for (size_t j = 0; j < cell.joints.size() && j < spec.parents.size(); ++j) {
    const int32_t p = spec.parents[j];
    if (p < 0) continue;
    at(cell.joints[static_cast<size_t>(p)], ax, ay);
    at(cell.joints[j], bx, by);
    cairo_move_to(cr, ax, ay);
    cairo_line_to(cr, bx, by);
  }
  for (size_t e = 0; e < cell.sites.size() && e < spec.site_parents.size(); ++e) {
    at(cell.joints[static_cast<size_t>(spec.site_parents[e])], ax, ay);
    at(cell.sites[e], bx, by);
    cairo_move_to(cr, ax, ay);
    cairo_line_to(cr, bx, by);
  }
  cairo_stroke(cr);

  canvas.SetColor(kJoint);
  const double dot_radius = DotRadius(spec);
  for (const Vec3& p : cell.joints) {
    at(p, ax, ay);
    cairo_new_sub_path(cr);
    cairo_arc(cr, ax, ay, dot_radius, 0, 2 * M_PI);
  }
  cairo_fill(cr);
  if (spec.draw_names) {
    canvas.SetColor(kName);
    for (size_t j = 0; j < cell.joints.size() && j < spec.names.size(); ++j) {
      at(cell.joints[j], ax, ay);
      canvas.Text(spec.names[j], ax + 4, ay, 8, 0, 0.5);
    }
  }
}

}  // namespace

bool DrawContactSheet(const SheetSpec& spec, std::string& png, std::string& error, SheetProjection* projection) {
  const SheetLayout grid = SheetGrid(spec.cells.size(), spec.cell_px);
  Canvas canvas(grid.columns * grid.cell_px, grid.rows * grid.cell_px);
  if (!canvas.ok()) return canvas.EncodePng(png, error);

  // One camera and one framing for every cell: the box of every point of every pose.
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const PoseCell& cell : spec.cells) {
    for (const auto* points : {&cell.joints, &cell.sites, &cell.vertices}) {
      for (const Vec3& p : *points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
  }
  if (!(hi.x() >= lo.x())) lo = hi = Vec3::Zero();
  const Camera camera = MakeCamera(spec.view, 0.5 * (lo + hi), (hi - lo).norm());
  std::vector<Projected> ground, all;
  for (const Vec3& corner : GroundCorners(lo, hi)) ground.push_back(camera.Project(corner));
  all = ground;
  for (const PoseCell& cell : spec.cells) {
    for (const Vec3& p : cell.joints) all.push_back(camera.Project(p));
    for (const Vec3& p : cell.sites) all.push_back(camera.Project(p));
    for (const Vec3& p : cell.vertices) all.push_back(camera.Project(p));
  }
  const double margin = std::max(6.0, 0.06 * grid.cell_px);
  const double draw_w = grid.cell_px - 2 * margin, draw_h = grid.cell_px - grid.caption_px - 2 * margin;
  const Framing framing = FrameAll(all, std::max(draw_w, 1.0), std::max(draw_h, 1.0));
  if (projection) {
    *projection = {camera.right, camera.up, camera.forward, camera.eye, camera.perspective,
                   framing.scale, framing.u0, framing.v0, margin, DotRadius(spec)};
  }

  cairo_t* cr = canvas.cr();
  for (size_t i = 0; i < spec.cells.size(); ++i) {
    const double x0 = static_cast<double>(static_cast<int>(i) % grid.columns * grid.cell_px);
    const double y0 = static_cast<double>(static_cast<int>(i) / grid.columns * grid.cell_px);
    cairo_save(cr);
    cairo_rectangle(cr, x0, y0, grid.cell_px, grid.cell_px);
    cairo_clip(cr);
    DrawCell(canvas, spec, spec.cells[i], camera, framing, ground, x0, y0, margin);
    canvas.SetColor(kInk);
    canvas.Text(spec.cells[i].caption, x0 + 0.5 * grid.cell_px, y0 + grid.cell_px - 0.5 * grid.caption_px,
                0.7 * grid.caption_px, 0.5, 0.5);
    canvas.SetColor(kBorder);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, x0 + 0.5, y0 + 0.5, grid.cell_px - 1, grid.cell_px - 1);
    cairo_stroke(cr);
    cairo_restore(cr);
  }
  return canvas.EncodePng(png, error);
}

namespace {

constexpr PicturesPluginTable kTable{{kPicturesPluginAbi, MOCAP_PLUGIN_VERSION}, &DrawPlot, &DrawContactSheet};

}  // namespace
}  // namespace mocap::pictures

MOCAP_PLUGIN_ENTRY(pictures) { return &mocap::pictures::kTable; }
