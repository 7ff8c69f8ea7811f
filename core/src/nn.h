// Neighbour searches (internal to core): the nearest point on a flann kd-tree, one query at a
// time, and fixed-radius neighbourhoods on a hash grid.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <vector>

#include <Eigen/Core>

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/result_set.h>

#include "voxel.h"

namespace fg::detail {

/// A kd-tree over 3D points. flann's knnSearch opens an OpenMP parallel region on every call,
/// even with one thread, and PCL's KdTreeFLANN calls it once per query point: on this project's
/// machine (a VM, where the region's futex calls are slow) that cost four times the search
/// itself and most of the registration's time (docs/PERFORMANCE.md). This calls the tree's own
/// search directly: the same tree (leaf size 15, as PCL's), the same exact results.
class KdTree3 {
 public:
  /// `xyz`: point k at xyz[k * stride], xyz[k * stride + 1], xyz[k * stride + 2].
  void build(const float* xyz, std::size_t n, std::size_t stride) {
    data_.resize(3 * n);
    for (std::size_t k = 0; k < n; ++k)
      for (int a = 0; a < 3; ++a) data_[3 * k + std::size_t(a)] = xyz[k * stride + std::size_t(a)];
    index_.reset();
    if (n == 0) return;
    index_ = std::make_unique<Index>(flann::Matrix<float>(data_.data(), n, 3), flann::KDTreeSingleIndexParams(15));
    index_->buildIndex();
  }
  bool empty() const { return !index_; }
  /// The nearest point to `q` (3 floats): its index, or -1 when the tree is empty; `d2` its
  /// squared distance.
  int nearest(const float* q, float& d2) const {
    if (!index_) return -1;
    flann::KNNSimpleResultSet<float> rs(1);
    index_->findNeighbors(rs, q, params_);
    if (rs.size() == 0) return -1;
    std::size_t i = 0;
    rs.copy(&i, &d2, 1);
    return int(i);
  }
  /// The nearest point to `q` within sqrt(max_d2) (d2 <= max_d2), or -1: the search skips the
  /// branches beyond it from the start, so a point with no neighbour near costs little (most of a
  /// view's points against a view that sees another side). The same point as nearest() when
  /// that one is within reach.
  int nearestWithin(const float* q, float max_d2, float& d2) const {
    if (!index_) return -1;
    Within rs(std::nextafter(max_d2, std::numeric_limits<float>::max()));
    index_->findNeighbors(rs, q, params_);
    if (rs.index < 0) return -1;
    d2 = rs.best;
    return rs.index;
  }

 private:
  using Index = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;
  /// One nearest point, closer than `best` (strictly, as flann's KNNSimpleResultSet keeps it).
  struct Within : flann::ResultSet<float> {
    explicit Within(float limit) : best(limit) {}
    bool full() const override { return true; }
    void addPoint(float dist, std::size_t i) override {
      if (dist < best) best = dist, index = int(i);
    }
    float worstDist() const override { return best; }
    float best;
    int index = -1;
  };
  std::vector<float> data_;
  std::unique_ptr<Index> index_;
  flann::SearchParams params_{-1, 0.0f, false};
};

/// The points within a fixed radius of a query: a hash grid of cells of that radius, the 27
/// cells around the query searched. Exact (every point within the radius, nothing else), for
/// radius searches on many points where a kd-tree's per-query cost dominates. The cells are an
/// open-addressing table (linear probing): a look-up is a few nanoseconds.
class RadiusGrid {
 public:
  /// `xyz`: point k at xyz[k * stride] (x, y, z); the points must outlive the grid.
  RadiusGrid(const float* xyz, std::size_t n, std::size_t stride, float radius)
      : xyz_(xyz), stride_(stride), r2_(radius * radius), inv_(1.0f / radius) {
    std::vector<std::int64_t> key(n);
    for (std::size_t k = 0; k < n; ++k) key[k] = voxelKey(point(k), inv_, 0, 0, 0);
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0);
    std::sort(order_.begin(), order_.end(), [&](int a, int b) { return key[std::size_t(a)] < key[std::size_t(b)]; });
    std::size_t size = 16;
    while (size < 2 * n) size *= 2;
    mask_ = size - 1;
    slots_.assign(size, Slot{kEmpty, 0, 0});
    for (std::size_t s = 0; s < n;) {
      std::size_t e = s + 1;
      const std::int64_t k = key[std::size_t(order_[s])];
      while (e < n && key[std::size_t(order_[e])] == k) ++e;
      std::size_t h = hash(k);
      while (slots_[h].key != kEmpty) h = (h + 1) & mask_;
      slots_[h] = Slot{k, int(s), int(e)};
      s = e;
    }
  }
  Eigen::Vector3f point(std::size_t k) const {
    return Eigen::Vector3f(xyz_[k * stride_], xyz_[k * stride_ + 1], xyz_[k * stride_ + 2]);
  }
  /// For every point i: f(i, the indices of the points within the radius of point i, itself
  /// included). Cell by cell: the 27 cells around a cell are looked up once for all its points.
  template <class Index, class F>
  void forEachNeighbourhood(std::vector<Index>& nb, F&& f) const {
    std::vector<int> cand;
    std::vector<Eigen::Vector3f> cand_xyz;
    for (std::size_t s = 0; s < order_.size();) {
      const Eigen::Vector3f p0 = point(std::size_t(order_[s]));
      const Slot* self = find(voxelKey(p0, inv_, 0, 0, 0));
      cand.clear();
      cand_xyz.clear();
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const Slot* c = find(voxelKey(p0, inv_, dx, dy, dz));
            if (!c) continue;
            for (int t = c->begin; t < c->end; ++t) {
              cand.push_back(order_[std::size_t(t)]);
              cand_xyz.push_back(point(std::size_t(order_[std::size_t(t)])));
            }
          }
      for (int t = self->begin; t < self->end; ++t) {
        const int i = order_[std::size_t(t)];
        const Eigen::Vector3f q = point(std::size_t(i));
        nb.clear();
        for (std::size_t k = 0; k < cand.size(); ++k)
          if ((cand_xyz[k] - q).squaredNorm() <= r2_) nb.push_back(Index(cand[k]));
        f(std::size_t(i), nb);
      }
      s = std::size_t(self->end);
    }
  }

 private:
  static constexpr std::int64_t kEmpty = -1;  // voxelKey packs 63 bits: never -1
  struct Slot {
    std::int64_t key;
    int begin, end;  // the cell's points: order_[begin .. end)
  };
  std::size_t hash(std::int64_t k) const {
    return std::size_t((std::uint64_t(k) * 0x9E3779B97F4A7C15ull) >> 20) & mask_;
  }
  const Slot* find(std::int64_t k) const {
    for (std::size_t h = hash(k);; h = (h + 1) & mask_) {
      if (slots_[h].key == k) return &slots_[h];
      if (slots_[h].key == kEmpty) return nullptr;
    }
  }
  const float* xyz_;
  std::size_t stride_;
  float r2_, inv_;
  std::vector<int> order_;
  std::vector<Slot> slots_;
  std::size_t mask_ = 0;
};

}  // namespace fg::detail
