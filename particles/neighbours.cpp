#include "neighbours.hpp"

#include <algorithm>
#include <stdexcept>

#include "cell_grid.hpp"

namespace ldem {

std::vector<ParticlePair> find_close_pairs(const Packing& packing, double relative_tolerance) {
  std::vector<ParticlePair> pairs;
  const std::size_t n = packing.size();
  if (n == 0) return pairs;
  if (!(relative_tolerance >= 0.0)) {
    throw std::invalid_argument("neighbour search: the gap tolerance must be >= 0");
  }
  Vec3 lower = {packing.x[0], packing.y[0], packing.z[0]}, upper = lower;
  double max_radius = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 c = {packing.x[i], packing.y[i], packing.z[i]};
    for (int d = 0; d < 3; ++d) {
      lower[d] = std::min(lower[d], c[d]);
      upper[d] = std::max(upper[d], c[d]);
    }
    max_radius = std::max(max_radius, packing.radius[i]);
  }
  if (!(max_radius > 0.0)) throw std::invalid_argument("neighbour search: radii must be > 0");
  // A close pair has |c_i − c_j| ≤ r_i + r_j + tol·min(r) ≤ 2·R_max·(1 + tol): one cell side.
  detail::CellGrid grid(lower, upper, 2.0 * max_radius * (1.0 + relative_tolerance),
                        packing.dimension);
  for (std::uint32_t i = 0; i < n; ++i) grid.insert(i, {packing.x[i], packing.y[i], packing.z[i]});
  std::vector<ParticlePair> mine;
  for (std::uint32_t i = 0; i < n; ++i) {
    mine.clear();
    grid.for_each_near({packing.x[i], packing.y[i], packing.z[i]}, [&](std::uint32_t j) {
      if (j <= i) return;
      const double gap = pair_gap(packing.x[i], packing.y[i], packing.z[i], packing.radius[i],
                                  packing.x[j], packing.y[j], packing.z[j], packing.radius[j]);
      if (gap <= relative_tolerance * std::min(packing.radius[i], packing.radius[j])) {
        mine.push_back({i, j, gap});
      }
    });
    std::sort(mine.begin(), mine.end(),
              [](const ParticlePair& a, const ParticlePair& b) { return a.j < b.j; });
    pairs.insert(pairs.end(), mine.begin(), mine.end());
  }
  return pairs;
}

}  // namespace ldem
