// SPDX-License-Identifier: MIT
// The vertex solve: its result satisfies the normal equations G^T (G Y - B) = 0 for any edges,
// reproduces a mesh from that mesh's own edges, fixes and places every connected component on
// its own (anchored on its shallowest part), and knows the triangles it was factored for.
#include "mocap/body/scape_solver.h"

#include <gtest/gtest.h>

#include <random>

#include "mocap/body/scape_conventions.h"
#include "scape_test_mesh.h"

namespace mocap::body {
namespace {

using test::MakeLimbModel;

Vec3 Position(std::span<const double> y, size_t v) { return Vec3(y[3 * v], y[3 * v + 1], y[3 * v + 2]); }

std::vector<Vec3> EdgesOf(const ScapeModel& m, std::span<const double> positions) {
  std::vector<Vec3> edges;
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    const std::array<Vec3, 2> e = TemplateEdges(positions, m.triangles, k);
    edges.insert(edges.end(), {e[0], e[1]});
  }
  return edges;
}

Vec3 Mean(std::span<const double> y, std::span<const uint32_t> vertices) {
  Vec3 sum = Vec3::Zero();
  for (uint32_t v : vertices) sum += Position(y, v);
  return sum / static_cast<double>(vertices.size());
}

TEST(ScapeSolver, SolutionSatisfiesTheNormalEquations) {
  const ScapeModel m = MakeLimbModel();
  const std::optional<ScapeSolver> solver = ScapeSolver::Factor(m);
  ASSERT_TRUE(solver);
  ASSERT_EQ(solver->components().size(), 1u);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> edges(2 * m.triangle_count());
  for (Vec3& e : edges) e = Vec3(u(rng), u(rng), u(rng));
  const std::vector<Vec3> target = {Vec3(0.25, -3, 8)};
  std::vector<double> y(3 * m.vertex_count());
  ScapeSolver::Scratch scratch;
  solver->Solve(edges, target, y, scratch);
  // Gradient of the least-squares energy at every vertex (the fixed one included).
  std::vector<Vec3> gradient(m.vertex_count(), Vec3::Zero());
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    for (size_t j = 1; j < 3; ++j) {
      const uint32_t a = m.triangles[3 * k], b = m.triangles[3 * k + j];
      const Vec3 r = Position(y, b) - Position(y, a) - edges[2 * k + j - 1];
      gradient[b] += r;
      gradient[a] -= r;
    }
  }
  double largest = 0;
  for (const Vec3& g : gradient) largest = std::max(largest, g.norm());
  EXPECT_LE(largest, 1e-11);
  EXPECT_LE((Mean(y, solver->components()[0].anchor_vertices) - target[0]).norm(), 1e-12);
}

TEST(ScapeSolver, ReproducesAMeshFromItsOwnEdges) {
  const ScapeModel m = MakeLimbModel();
  const std::optional<ScapeSolver> solver = ScapeSolver::Factor(m);
  ASSERT_TRUE(solver);
  Mat3 a;
  a << 1.3, 0.2, -0.1, 0.4, 0.8, 0.3, 0, -0.5, 1.1;
  std::vector<double> deformed(m.template_positions.size());
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    Eigen::Map<Vec3> out(&deformed[3 * v]);
    out = a * Position(m.template_positions, v) + Vec3(3, 4, 5);
  }
  std::vector<double> y(deformed.size());
  ScapeSolver::Scratch scratch;
  solver->Solve(EdgesOf(m, deformed), std::vector<Vec3>{Mean(deformed, solver->components()[0].anchor_vertices)}, y,
                scratch);
  for (size_t i = 0; i < y.size(); ++i) EXPECT_NEAR(y[i], deformed[i], 1e-12) << "coordinate " << i;
}

TEST(ScapeSolver, PlacesEachComponentOnItsOwn) {
  // The limb and a copy of its upper half alone, shifted by 3 along x: two components, the copy
  // made only of part 1 ("lower", driven by the child joint), so that part anchors it.
  ScapeModel m = MakeLimbModel();
  const auto vertices = static_cast<uint32_t>(m.vertex_count());
  const size_t triangles = m.triangle_count();
  for (size_t v = 0; v < vertices; ++v) {
    const Vec3 p = Position(m.template_positions, v) + Vec3(3, 0, 0);
    m.template_positions.insert(m.template_positions.end(), {p.x(), p.y(), p.z()});
  }
  std::vector<uint8_t> used(2 * vertices, 1);
  for (size_t k = 0; k < triangles; ++k) {
    if (m.triangle_parts[k] != 1) continue;
    for (size_t c = 0; c < 3; ++c) m.triangles.push_back(m.triangles[3 * k + c] + vertices);
    m.triangle_parts.push_back(1);
  }
  // Drop the copy's vertices that no copied triangle uses: renumber what is left.
  std::fill(used.begin() + vertices, used.end(), 0);
  for (size_t i = 3 * triangles; i < m.triangles.size(); ++i) used[m.triangles[i]] = 1;
  std::vector<uint32_t> renumbered(used.size());
  std::vector<double> kept;
  uint32_t next = 0;
  for (uint32_t v = 0; v < used.size(); ++v) {
    if (!used[v]) continue;
    renumbered[v] = next++;
    kept.insert(kept.end(), m.template_positions.begin() + 3 * v, m.template_positions.begin() + 3 * v + 3);
  }
  for (uint32_t& v : m.triangles) v = renumbered[v];
  m.template_positions = kept;
  m.pose_regression = IdentityPoseRegression(m.triangle_count());
  m.shape = IdentityShapeBasis(m.triangle_count());
  ASSERT_EQ(m.Validate(), "");

  const std::optional<ScapeSolver> solver = ScapeSolver::Factor(m);
  ASSERT_TRUE(solver);
  ASSERT_EQ(solver->components().size(), 2u);
  EXPECT_EQ(solver->components()[0].fixed_vertex, 0u);
  EXPECT_EQ(solver->components()[0].anchor_part, 0u);
  EXPECT_EQ(solver->components()[1].fixed_vertex, vertices);
  EXPECT_EQ(solver->components()[1].anchor_part, 1u);
  EXPECT_EQ(solver->components()[0].vertex_count + solver->components()[1].vertex_count, m.vertex_count());
  const std::vector<Vec3> targets = {Vec3(1, 2, 3), Vec3(-4, 5, 6)};
  std::vector<double> y(m.template_positions.size());
  ScapeSolver::Scratch scratch;
  solver->Solve(EdgesOf(m, m.template_positions), targets, y, scratch);
  for (size_t c = 0; c < 2; ++c) {
    const ScapeComponent& component = solver->components()[c];
    EXPECT_LE((Mean(y, component.anchor_vertices) - targets[c]).norm(), 1e-12) << "component " << c;
    // Each component moves rigidly by its own translation.
    const Vec3 shift = targets[c] - component.template_anchor_mean;
    const uint32_t v = component.fixed_vertex;
    EXPECT_LE((Position(y, v) - Position(m.template_positions, v) - shift).norm(), 1e-12) << "component " << c;
  }
}

TEST(ScapeSolver, KnowsTheTrianglesItWasFactoredFor) {
  ScapeModel m = MakeLimbModel();
  const std::optional<ScapeSolver> solver = ScapeSolver::Factor(m);
  ASSERT_TRUE(solver);
  EXPECT_TRUE(solver->Fits(m));
  EXPECT_GT(solver->factor_nonzeros(), m.vertex_count());
  std::swap(m.triangles[1], m.triangles[2]);
  EXPECT_FALSE(solver->Fits(m));
}

TEST(ScapeSolver, RefusesAnInvalidModel) {
  ScapeModel m = MakeLimbModel();
  m.triangles[0] = 9999;
  std::string error;
  EXPECT_FALSE(ScapeSolver::Factor(m, &error));
  EXPECT_NE(error.find("vertex 9999"), std::string::npos) << error;
}

}  // namespace
}  // namespace mocap::body
