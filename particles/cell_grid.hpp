#pragma once
// A uniform cell grid over a bounding box with linked lists (head per cell, next per point):
// insertion without allocation per cell, queries over the 3×3×3 (3×3 in 2D) block of cells
// around a point.  With a cell side ≥ the largest interaction distance, that block holds every
// point that can interact with the query point.  Used by the packing generator and the bond
// search; internal to particles/.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

namespace ldem::detail {

class CellGrid {
 public:
  static constexpr std::uint32_t kEnd = std::numeric_limits<std::uint32_t>::max();

  CellGrid(const std::array<double, 3>& lower, const std::array<double, 3>& upper, double cell,
           int dimension)
      : lower_(lower), cell_(cell), dimension_(dimension) {
    std::size_t total = 1;
    for (int d = 0; d < 3; ++d) {
      const double extent = std::max(upper[d] - lower[d], 0.0);
      const double n = d < dimension ? std::floor(extent / cell) + 1.0 : 1.0;
      if (n > 1e7) throw std::invalid_argument("cell grid: too many cells along an axis");
      count_[d] = static_cast<int>(n);
      total *= static_cast<std::size_t>(count_[d]);
    }
    if (total > (std::size_t{1} << 31)) throw std::invalid_argument("cell grid: too many cells");
    head_.assign(total, kEnd);
  }

  void insert(std::uint32_t id, const std::array<double, 3>& p) {
    if (next_.size() <= id) next_.resize(id + 1, kEnd);
    const std::size_t c = flat(cell_of(p));
    next_[id] = head_[c];
    head_[c] = id;
  }

  // Calls f(id) for every point stored in the cells around p.
  template <class F>
  void for_each_near(const std::array<double, 3>& p, F&& f) const {
    const std::array<int, 3> c = cell_of(p);
    std::array<int, 3> lo{}, hi{};
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::max(c[d] - 1, 0);
      hi[d] = std::min(c[d] + 1, count_[d] - 1);
    }
    for (int k = lo[2]; k <= hi[2]; ++k)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int i = lo[0]; i <= hi[0]; ++i)
          for (std::uint32_t id = head_[flat({i, j, k})]; id != kEnd; id = next_[id]) f(id);
  }

 private:
  [[nodiscard]] std::array<int, 3> cell_of(const std::array<double, 3>& p) const {
    std::array<int, 3> c{};
    for (int d = 0; d < 3; ++d) {
      const double t = d < dimension_ ? std::floor((p[d] - lower_[d]) / cell_) : 0.0;
      c[d] = static_cast<int>(std::clamp(t, 0.0, static_cast<double>(count_[d] - 1)));
    }
    return c;
  }
  [[nodiscard]] std::size_t flat(const std::array<int, 3>& c) const {
    return (static_cast<std::size_t>(c[2]) * static_cast<std::size_t>(count_[1]) +
            static_cast<std::size_t>(c[1])) *
               static_cast<std::size_t>(count_[0]) +
           static_cast<std::size_t>(c[0]);
  }

  std::array<double, 3> lower_;
  double cell_;
  int dimension_;
  std::array<int, 3> count_{};
  std::vector<std::uint32_t> head_, next_;
};

}  // namespace ldem::detail
