#pragma once
// A small k-d tree over 3D points (nanoflann), for nearest and k-nearest queries.

#include <Eigen/Core>
#include <nanoflann.hpp>

#include <cstdint>
#include <memory>
#include <vector>

namespace coverpath::detail {

class PointIndex {
 public:
  explicit PointIndex(std::vector<Eigen::Vector3d> points) : cloud_{std::move(points)} {
    if (!cloud_.points.empty()) {
      tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
      tree_->buildIndex();
    }
  }
  std::size_t size() const { return cloud_.points.size(); }
  const Eigen::Vector3d& point(std::size_t i) const { return cloud_.points[i]; }

  // Index of the nearest point (ties broken by nanoflann's traversal).
  std::int32_t nearest(const Eigen::Vector3d& q) const {
    std::size_t index = 0;
    double d2 = 0.0;
    tree_->knnSearch(q.data(), 1, &index, &d2);
    return static_cast<std::int32_t>(index);
  }
  // The k nearest points, nearest first.
  void knn(const Eigen::Vector3d& q, std::size_t k, std::vector<std::size_t>& index, std::vector<double>& d2) const {
    k = std::min(k, size());
    index.resize(k);
    d2.resize(k);
    const std::size_t found = tree_->knnSearch(q.data(), k, index.data(), d2.data());
    index.resize(found);
    d2.resize(found);
  }

 private:
  struct Cloud {
    std::vector<Eigen::Vector3d> points;
    std::size_t kdtree_get_point_count() const { return points.size(); }
    double kdtree_get_pt(std::size_t i, std::size_t dim) const { return points[i][static_cast<int>(dim)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3, std::size_t>;
  Cloud cloud_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace coverpath::detail
