// SPDX-License-Identifier: MIT
// Learning the pose and shape models of a SCAPE body (scape_training.h).
#include <Eigen/Eigenvalues>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <tuple>

#include "mocap/body/scape_conventions.h"
#include "mocap/body/scape_training.h"

namespace mocap::body {
namespace {

using TrianglePair = std::pair<uint32_t, uint32_t>;

double MeanEdgeLength(const ScapeModel& m) {
  double sum = 0;
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    const std::array<Vec3, 2> e = TemplateEdges(m.template_positions, m.triangles, k);
    sum += e[0].norm() + e[1].norm() + (e[1] - e[0]).norm();
  }
  return sum / (3.0 * static_cast<double>(m.triangle_count()));
}

// Pairs of triangles sharing an edge (both in one part when `same_part`).
std::vector<TrianglePair> AdjacentTriangles(const ScapeModel& m, bool same_part) {
  std::vector<std::tuple<uint32_t, uint32_t, uint32_t>> edges;  // (low vertex, high vertex, triangle)
  for (uint32_t k = 0; k < m.triangle_count(); ++k) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = m.triangles[3 * k + c], b = m.triangles[3 * k + (c + 1) % 3];
      edges.emplace_back(std::min(a, b), std::max(a, b), k);
    }
  }
  std::sort(edges.begin(), edges.end());
  std::vector<TrianglePair> pairs;
  for (size_t i = 0; i < edges.size(); ++i) {
    for (size_t j = i + 1; j < edges.size() && std::get<0>(edges[j]) == std::get<0>(edges[i]) &&
                           std::get<1>(edges[j]) == std::get<1>(edges[i]);
         ++j) {
      const uint32_t a = std::get<2>(edges[i]), b = std::get<2>(edges[j]);
      if (!same_part || m.triangle_parts[a] == m.triangle_parts[b]) pairs.emplace_back(a, b);
    }
  }
  return pairs;
}

// The smoothed per-triangle 3x3 fit  sum_kj |M_k u_kj - t_kj|^2 + w sum_pairs |M_a - M_b|^2 + eps |M_k - I|^2:
// one system per row of M, all sharing the matrix built from the source edges u (2 per triangle).
class DeformationFit {
 public:
  bool Build(std::span<const Vec3> sources, std::span<const TrianglePair> pairs, double smoothness, double eps) {
    const Eigen::Index n = static_cast<Eigen::Index>(sources.size() / 2 * 3);
    std::vector<Eigen::Triplet<double>> t;
    for (size_t k = 0; k < sources.size() / 2; ++k) {
      const Mat3 block = sources[2 * k] * sources[2 * k].transpose() +
                         sources[2 * k + 1] * sources[2 * k + 1].transpose() + eps * Mat3::Identity();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) t.emplace_back(Eigen::Index(3 * k + r), Eigen::Index(3 * k + c), block(r, c));
      }
    }
    for (const auto& [a, b] : pairs) {
      for (int c = 0; c < 3; ++c) {
        const Eigen::Index ia = 3 * Eigen::Index(a) + c, ib = 3 * Eigen::Index(b) + c;
        t.emplace_back(ia, ia, smoothness);
        t.emplace_back(ib, ib, smoothness);
        t.emplace_back(ia, ib, -smoothness);
        t.emplace_back(ib, ia, -smoothness);
      }
    }
    Eigen::SparseMatrix<double> a(n, n);
    a.setFromTriplets(t.begin(), t.end());
    solver_.compute(a);
    sources_.assign(sources.begin(), sources.end());
    eps_ = eps;
    return solver_.info() == Eigen::Success;
  }

  // M_k for targets t (2 per triangle, matching the sources).
  std::vector<Mat3> Solve(std::span<const Vec3> targets) const {
    const size_t p = sources_.size() / 2;
    Eigen::MatrixXd rhs(Eigen::Index(3 * p), 3);
    for (size_t k = 0; k < p; ++k) {
      const Mat3 b = sources_[2 * k] * targets[2 * k].transpose() +
                     sources_[2 * k + 1] * targets[2 * k + 1].transpose() + eps_ * Mat3::Identity();
      rhs.middleRows<3>(Eigen::Index(3 * k)) = b;  // column l: row l of M_k
    }
    const Eigen::MatrixXd x = solver_.solve(rhs);
    std::vector<Mat3> out(p);
    for (size_t k = 0; k < p; ++k) out[k] = x.middleRows<3>(Eigen::Index(3 * k)).transpose();
    return out;
  }

 private:
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver_;
  std::vector<Vec3> sources_;
  double eps_ = 0;
};

std::vector<Vec3> MeshEdges(const ScapeModel& m, std::span<const double> positions) {
  std::vector<Vec3> edges(2 * m.triangle_count());
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    const std::array<Vec3, 2> e = TemplateEdges(positions, m.triangles, k);
    edges[2 * k] = e[0];
    edges[2 * k + 1] = e[1];
  }
  return edges;
}

std::vector<Quat> RestRotations(const Skeleton& sk) {
  std::vector<Quat> out;
  for (const Transform& t : sk.rest_local) out.push_back(t.rotation);
  return out;
}

// The regression input of every part in a pose.
std::vector<TwistInput> PartInputs(const ScapeModel& m, std::span<const Quat> local) {
  const std::vector<int32_t> references = TwistReferences(m);
  const std::vector<Mat3> rest = WorldRotations(m.skeleton.parents, RestRotations(m.skeleton));
  const std::vector<Mat3> world = WorldRotations(m.skeleton.parents, local);
  std::vector<TwistInput> inputs;
  for (const ScapePart& part : m.parts) inputs.push_back(PartTwistInput(part.regression_joints, references, rest, world));
  return inputs;
}

double Eps(const ScapeModel& m) {
  const double e = MeanEdgeLength(m);
  return 1e-6 * e * e;
}

// Solves each part's regression from the accumulated X^T X (per part) and X^T Q (per triangle).
void SolveRegression(ScapeModel& m, const std::vector<Eigen::Matrix<double, 7, 7>>& xtx,
                     const std::vector<Eigen::Matrix<double, 7, 9>>& xtq, double ridge) {
  std::vector<Eigen::LDLT<Eigen::Matrix<double, 7, 7>>> factors;
  for (Eigen::Matrix<double, 7, 7> n : xtx) {
    const double scale = ridge * std::max(1.0, n(6, 6));  // n(6, 6) = the number of poses
    for (int i = 0; i < 6; ++i) n(i, i) += scale;
    factors.emplace_back(n);
  }
  m.pose_regression.assign(kScapeCoefficientsPerTriangle * m.triangle_count(), 0.0);
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    const Eigen::Matrix<double, 7, 9> a = factors[m.triangle_parts[k]].solve(xtq[k]);
    for (int e = 0; e < 9; ++e) {
      for (int c = 0; c < 7; ++c) m.pose_regression[kScapeCoefficientsPerTriangle * k + 7 * e + c] = a(c, e);
    }
  }
}

}  // namespace

std::string LearnPoseModel(ScapeModel& model, std::span<const ScapeTrainingMesh> poses,
                           const ScapeTrainingOptions& options) {
  if (poses.empty()) return "no training poses";
  if (std::string e = model.Validate(); !e.empty()) return e;
  const size_t joints = static_cast<size_t>(model.skeleton.joint_count());
  for (size_t i = 0; i < poses.size(); ++i) {
    if (poses[i].positions.size() != model.template_positions.size() || poses[i].local_rotations.size() != joints)
      return "training pose " + std::to_string(i) + " does not match the template's vertices or the skeleton's joints";
  }
  const std::vector<Vec3> vhat = MeshEdges(model, model.template_positions);
  DeformationFit fit;
  if (!fit.Build(vhat, AdjacentTriangles(model, true), options.smoothness_factor * MeanEdgeLength(model), Eps(model)))
    return "the pose fit's matrix could not be factored";
  const std::vector<Mat3> rest_world = WorldRotations(model.skeleton.parents, RestRotations(model.skeleton));
  std::vector<Eigen::Matrix<double, 7, 7>> xtx(model.parts.size(), Eigen::Matrix<double, 7, 7>::Zero());
  std::vector<Eigen::Matrix<double, 7, 9>> xtq(model.triangle_count(), Eigen::Matrix<double, 7, 9>::Zero());
  for (const ScapeTrainingMesh& pose : poses) {
    const std::vector<Mat3> world = WorldRotations(model.skeleton.parents, pose.local_rotations);
    const std::vector<TwistInput> inputs = PartInputs(model, pose.local_rotations);
    std::vector<Vec3> targets = MeshEdges(model, pose.positions);
    for (size_t k = 0; k < model.triangle_count(); ++k) {
      const size_t d = static_cast<size_t>(model.parts[model.triangle_parts[k]].driving_joint);
      const Mat3 r = PartRotation(world[d], rest_world[d]);
      targets[2 * k] = r.transpose() * targets[2 * k];
      targets[2 * k + 1] = r.transpose() * targets[2 * k + 1];
    }
    const std::vector<Mat3> q = fit.Solve(targets);
    for (size_t p = 0; p < inputs.size(); ++p) xtx[p] += inputs[p] * inputs[p].transpose();
    for (size_t k = 0; k < q.size(); ++k) {
      const Eigen::Matrix<double, 9, 1> entries = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(
          Eigen::Matrix<double, 3, 3, Eigen::RowMajor>(q[k]).data());
      xtq[k] += inputs[model.triangle_parts[k]] * entries.transpose();
    }
  }
  SolveRegression(model, xtx, xtq, options.ridge);
  return {};
}

namespace {

// The rest-pose S fit of a model: sources Q_k(rest) vhat_kj, smoothness over all adjacent triangles.
std::unique_ptr<DeformationFit> BuildShapeFit(const ScapeModel& m, const ScapeTrainingOptions& options) {
  const TwistInput rest = MakeTwistInput(Vec3::Zero(), Vec3::Zero());
  std::vector<Vec3> sources = MeshEdges(m, m.template_positions);
  for (size_t k = 0; k < m.triangle_count(); ++k) {
    const Mat3 q = PoseDeformation(
        std::span<const double>(m.pose_regression).subspan(kScapeCoefficientsPerTriangle * k, kScapeCoefficientsPerTriangle),
        rest);
    sources[2 * k] = q * sources[2 * k];
    sources[2 * k + 1] = q * sources[2 * k + 1];
  }
  auto fit = std::make_unique<DeformationFit>();  // Eigen's factorizations do not move
  if (!fit->Build(sources, AdjacentTriangles(m, false), options.smoothness_factor * MeanEdgeLength(m), Eps(m)))
    return nullptr;
  return fit;
}

std::vector<double> Flatten(const std::vector<Mat3>& s) {
  std::vector<double> out(kScapeMatrixEntries * s.size());
  for (size_t k = 0; k < s.size(); ++k) {
    for (int e = 0; e < 9; ++e) out[9 * k + static_cast<size_t>(e)] = s[k](e / 3, e % 3);
  }
  return out;
}

// The number of components to keep from descending eigenvalues.
size_t ChooseComponents(const std::vector<double>& cumulative, const std::vector<double>& eigenvalues,
                        int components, double variance) {
  size_t nonzero = 0;
  while (nonzero < eigenvalues.size() && eigenvalues[nonzero] > 1e-12 * std::max(eigenvalues[0], 1e-300)) ++nonzero;
  if (components > 0) return std::min(nonzero, static_cast<size_t>(components));
  size_t k = 0;
  while (k < nonzero && (k == 0 || cumulative[k - 1] < variance)) ++k;
  return k;
}

}  // namespace

struct ScapeShapeFitter::Impl {
  const ScapeModel* model = nullptr;
  std::unique_ptr<DeformationFit> fit;
};

ScapeShapeFitter::ScapeShapeFitter(const ScapeModel& model, const ScapeTrainingOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->model = &model;
  impl_->fit = BuildShapeFit(model, options);
}

ScapeShapeFitter::~ScapeShapeFitter() = default;

bool ScapeShapeFitter::ok() const { return impl_->fit != nullptr; }

std::vector<double> ScapeShapeFitter::Deformations(std::span<const double> positions) const {
  if (!impl_->fit || positions.size() != impl_->model->template_positions.size()) return {};
  return Flatten(impl_->fit->Solve(MeshEdges(*impl_->model, positions)));
}

std::vector<double> ScapeShapeFitter::Coefficients(std::span<const double> positions) const {
  const ScapeShapeBasis& basis = impl_->model->shape;
  const std::vector<double> s = Deformations(positions);
  const size_t d = s.size();
  std::vector<double> beta(basis.component_count(), 0.0);
  if (d != basis.mean.size()) return beta;
  for (size_t c = 0; c < beta.size(); ++c) {
    double dot = 0;
    for (size_t i = 0; i < d; ++i) dot += basis.components[c * d + i] * (s[i] - basis.mean[i]);
    beta[c] = dot;
  }
  return beta;
}

std::vector<double> ShapeDeformationsOf(const ScapeModel& model, std::span<const double> positions,
                                        const ScapeTrainingOptions& options) {
  return ScapeShapeFitter(model, options).Deformations(positions);
}

std::string LearnShapeModel(ScapeModel& model, std::span<const std::vector<double>> bodies, int components,
                            double variance, ShapeTrainingReport* report, const ScapeTrainingOptions& options) {
  if (bodies.empty()) return "no training bodies";
  if (components <= 0 && !(variance > 0 && variance <= 1)) return "the explained variance must be in (0, 1]";
  if (std::string e = model.Validate(); !e.empty()) return e;
  for (size_t i = 0; i < bodies.size(); ++i) {
    if (bodies[i].size() != model.template_positions.size())
      return "training body " + std::to_string(i) + " does not have the template's vertex count";
  }
  const std::unique_ptr<DeformationFit> fit = BuildShapeFit(model, options);
  if (!fit) return "the shape fit's matrix could not be factored";
  const Eigen::Index d = Eigen::Index(kScapeMatrixEntries * model.triangle_count()), n = Eigen::Index(bodies.size());
  Eigen::MatrixXd x(d, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::vector<double> s = Flatten(fit->Solve(MeshEdges(model, bodies[static_cast<size_t>(i)])));
    x.col(i) = Eigen::Map<const Eigen::VectorXd>(s.data(), d);
  }
  const Eigen::VectorXd mean = x.rowwise().mean();
  x.colwise() -= mean;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(x.transpose() * x);
  ShapeTrainingReport r;
  double total = std::max(eig.eigenvalues().sum(), 1e-300), running = 0;
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    r.eigenvalues.push_back(std::max(0.0, eig.eigenvalues()[i]));
    running += r.eigenvalues.back();
    r.explained_variance.push_back(running / total);
  }
  const size_t k = ChooseComponents(r.explained_variance, r.eigenvalues, components, variance);
  ScapeShapeBasis basis;
  basis.mean.assign(mean.data(), mean.data() + d);
  basis.components.resize(static_cast<size_t>(d) * k);
  for (size_t c = 0; c < k; ++c) {
    const Eigen::VectorXd u = x * eig.eigenvectors().col(n - 1 - Eigen::Index(c)) / std::sqrt(r.eigenvalues[c]);
    std::copy(u.data(), u.data() + d, basis.components.begin() + static_cast<std::ptrdiff_t>(c * size_t(d)));
    basis.variances.push_back(r.eigenvalues[c] / static_cast<double>(std::max<Eigen::Index>(1, n - 1)));
  }
  model.shape = std::move(basis);
  if (report) *report = std::move(r);
  return {};
}

std::vector<double> FitShapeCoefficients(const ScapeModel& model, std::span<const double> positions,
                                         const ScapeTrainingOptions& options) {
  return ScapeShapeFitter(model, options).Coefficients(positions);
}

std::vector<double> TranslationFreeVertexDistances(std::span<const double> predicted, std::span<const double> target) {
  const size_t v = predicted.size() / 3;
  Vec3 offset = Vec3::Zero();
  for (size_t i = 0; i < v; ++i) {
    offset += Eigen::Map<const Vec3>(&target[3 * i]) - Eigen::Map<const Vec3>(&predicted[3 * i]);
  }
  offset /= static_cast<double>(std::max<size_t>(v, 1));
  std::vector<double> d(v);
  for (size_t i = 0; i < v; ++i) {
    d[i] = (Eigen::Map<const Vec3>(&predicted[3 * i]) + offset - Eigen::Map<const Vec3>(&target[3 * i])).norm();
  }
  return d;
}

VertexError TranslationFreeVertexError(std::span<const double> predicted, std::span<const double> target) {
  const std::vector<double> d = TranslationFreeVertexDistances(predicted, target);
  VertexError e;
  for (double x : d) {
    e.mean += x;
    e.max = std::max(e.max, x);
  }
  e.mean /= static_cast<double>(std::max<size_t>(d.size(), 1));
  return e;
}

}  // namespace mocap::body
