// SPDX-License-Identifier: MIT
// Nearest-neighbour queries over a fixed set of 3D points: a KD-tree of nanoflann's, over points
// this object owns (so the tree's reference to them stays valid: the object does not move).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <nanoflann.hpp>

namespace mocap::body::internal {

class PointTree {
 public:
  explicit PointTree(std::vector<Eigen::Vector3d> points)
      : points_(std::move(points)), adaptor_{&points_}, tree_(3, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
  PointTree(const PointTree&) = delete;
  PointTree& operator=(const PointTree&) = delete;

  // The min(k, size()) points nearest to q, nearest first: their indices and squared distances
  // (both arrays must hold k entries). Returns how many were found.
  size_t Nearest(const Eigen::Vector3d& q, size_t k, uint32_t* indices, double* squared_distances) const {
    nanoflann::KNNResultSet<double, uint32_t> result(k);
    result.init(indices, squared_distances);
    tree_.findNeighbors(result, q.data(), nanoflann::SearchParams());
    return result.size();
  }
  const Eigen::Vector3d& point(size_t i) const { return points_[i]; }
  size_t size() const { return points_.size(); }

 private:
  struct Adaptor {
    const std::vector<Eigen::Vector3d>* points;
    size_t kdtree_get_point_count() const { return points->size(); }
    double kdtree_get_pt(size_t i, size_t dim) const { return (*points)[i][static_cast<Eigen::Index>(dim)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>, Adaptor, 3, uint32_t>;

  std::vector<Eigen::Vector3d> points_;
  Adaptor adaptor_;
  Tree tree_;
};

}  // namespace mocap::body::internal
