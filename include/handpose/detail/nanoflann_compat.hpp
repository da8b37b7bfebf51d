// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <nanoflann.hpp>

namespace handpose::detail {

// nanoflann renamed SearchParams to SearchParameters in 1.5.0; Debian 12 ships 1.4.3.
#if defined(NANOFLANN_VERSION) && NANOFLANN_VERSION >= 0x150
using nanoflann_search_params = nanoflann::SearchParameters;
#else
using nanoflann_search_params = nanoflann::SearchParams;
#endif

/// Nearest point strictly closer than an initial squared bound. Implements the result-set
/// interface of nanoflann 1.4 through 1.12 (DistanceType and sort() are required from 1.6/1.7).
template <class Distance>
class BoundedNearest {
 public:
  using DistanceType = Distance;
  using IndexType = std::uint32_t;

  explicit BoundedNearest(Distance bound_squared) : worst_(bound_squared) {}

  [[nodiscard]] std::size_t size() const { return found_ ? 1 : 0; }
  [[nodiscard]] bool full() const { return true; }  // the bound prunes from the first node on
  [[nodiscard]] bool empty() const { return !found_; }
  bool addPoint(Distance dist, IndexType index) {  // NOLINT(readability-identifier-naming)
    if (dist < worst_) {
      worst_ = dist;
      index_ = index;
      found_ = true;
    }
    return true;
  }
  [[nodiscard]] Distance worstDist() const { return worst_; }  // NOLINT
  void sort() {}
  [[nodiscard]] IndexType index() const { return index_; }

 private:
  Distance worst_;
  IndexType index_ = 0;
  bool found_ = false;
};

/// Every point strictly closer than a squared bound, unsorted, appended to `out` as an Out
/// made of (the tree's slot, the squared distance in the tree's scalar).
template <class Distance, class Out>
class CollectWithin {
 public:
  using DistanceType = Distance;
  using IndexType = std::uint32_t;

  CollectWithin(Distance bound_squared, std::vector<Out>& out) : bound_(bound_squared), out_(&out) {}

  [[nodiscard]] std::size_t size() const { return out_->size(); }
  [[nodiscard]] bool full() const { return true; }
  [[nodiscard]] bool empty() const { return out_->empty(); }
  bool addPoint(Distance dist, IndexType index) {  // NOLINT(readability-identifier-naming)
    if (dist < bound_)
      out_->push_back(Out{index, dist});
    return true;
  }
  [[nodiscard]] Distance worstDist() const { return bound_; }  // NOLINT
  void sort() {}

 private:
  Distance bound_;
  std::vector<Out>* out_;
};

}  // namespace handpose::detail
