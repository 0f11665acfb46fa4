#include "packing.hpp"

#include <algorithm>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "cell_grid.hpp"
#include "neighbours.hpp"

namespace ldem {

double particle_measure(int dimension, double r) {
  return dimension == 2 ? std::numbers::pi * r * r : 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

namespace {

// Uniform double in [0, 1): the top 53 bits of one mt19937_64 output, exactly representable.
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// One object a fitted ball must touch: a particle (index) or a wall (index into region.walls).
struct Object {
  bool wall;
  std::uint32_t index;
  double surface_distance;  // from the trial point P [m]
};

// Solves the n×n system a·x = b (n ≤ 4) by Gaussian elimination with partial pivoting.
// Returns false for a (numerically) singular matrix: objects in a degenerate arrangement.
bool solve_small(int n, double a[4][4], double b[4]) {
  for (int col = 0; col < n; ++col) {
    int pivot = col;
    for (int row = col + 1; row < n; ++row) {
      if (std::abs(a[row][col]) > std::abs(a[pivot][col])) pivot = row;
    }
    if (!(std::abs(a[pivot][col]) > 1e-12)) return false;
    if (pivot != col) {
      for (int k = 0; k < n; ++k) std::swap(a[col][k], a[pivot][k]);
      std::swap(b[col], b[pivot]);
    }
    for (int row = col + 1; row < n; ++row) {
      const double f = a[row][col] / a[col][col];
      for (int k = col; k < n; ++k) a[row][k] -= f * a[col][k];
      b[row] -= f * b[col];
    }
  }
  for (int row = n - 1; row >= 0; --row) {
    double s = b[row];
    for (int k = row + 1; k < n; ++k) s -= a[row][k] * b[k];
    b[row] = s / a[row][row];
  }
  return true;
}

class Generator {
 public:
  Generator(const Region& region, const PackingSpec& spec)
      : region_(region),
        spec_(spec),
        dim_(region.dimension),
        grid_(region.lower, region.upper, 2.0 * spec.max_radius, region.dimension),
        rng_(spec.seed) {
    packing_.dimension = dim_;
  }

  Packing run() {
    const std::size_t insertions =
        spec_.random_insertions > 0
            ? spec_.random_insertions
            : static_cast<std::size_t>(
                  std::ceil(region_.measure / particle_measure(dim_, spec_.max_radius)));
    for (std::size_t k = 0; k < insertions; ++k) {
      const Vec3 p = random_point();
      const double r = spec_.min_radius + uniform01(rng_) * (spec_.max_radius - spec_.min_radius);
      if (fits(p, r)) add(p, r);
    }
    std::size_t failures = 0;
    while (failures < spec_.max_consecutive_failures) {
      if (fill_in_once()) {
        failures = 0;
      } else {
        ++failures;
      }
    }
    return std::move(packing_);
  }

 private:
  Vec3 random_point() {
    for (int attempt = 0; attempt < 1000000; ++attempt) {
      Vec3 p{};
      for (int d = 0; d < dim_; ++d) {
        p[d] = region_.lower[d] + uniform01(rng_) * (region_.upper[d] - region_.lower[d]);
      }
      if (region_.distance_to_boundary(p) >= 0.0) return p;
    }
    throw std::invalid_argument("packing: the region has no interior inside its bounding box");
  }

  [[nodiscard]] Vec3 centre(std::uint32_t i) const {
    return {packing_.x[i], packing_.y[i], packing_.z[i]};
  }

  // Inside the region and no overlap with any particle (gap ≥ 0, computed as the checks do).
  [[nodiscard]] bool fits(const Vec3& c, double r) const {
    if (region_.distance_to_boundary(c) < r) return false;
    bool free = true;
    grid_.for_each_near(c, [&](std::uint32_t j) {
      if (free && pair_gap(c[0], c[1], c[2], r, packing_.x[j], packing_.y[j], packing_.z[j],
                           packing_.radius[j]) < 0.0) {
        free = false;
      }
    });
    return free;
  }

  void add(const Vec3& c, double r) {
    const auto id = static_cast<std::uint32_t>(packing_.size());
    packing_.add(c[0], c[1], c[2], r);
    grid_.insert(id, c);
  }

  [[nodiscard]] double distance(const Object& o, const Vec3& c) const {
    if (o.wall) return region_.walls[o.index].distance(c);
    const Vec3 q = centre(o.index);
    const double dx = c[0] - q[0], dy = c[1] - q[1], dz = c[2] - q[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz) - packing_.radius[o.index];
  }
  [[nodiscard]] Vec3 gradient(const Object& o, const Vec3& c) const {
    if (o.wall) return region_.walls[o.index].gradient(c);
    const Vec3 q = centre(o.index);
    const Vec3 d = {c[0] - q[0], c[1] - q[1], c[2] - q[2]};
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (n == 0.0) return {0.0, 0.0, 0.0};
    return {d[0] / n, d[1] / n, d[2] / n};
  }

  // One fill-in attempt (phase 2 of the header comment).  True if a particle was added.
  bool fill_in_once() {
    const Vec3 p = random_point();
    const int needed = dim_ + 1;
    Object nearest[4];
    int found = 0;
    auto offer = [&](Object o) {
      // Keep the `needed` smallest surface distances, sorted (insertion into a tiny array).
      if (found == needed && o.surface_distance >= nearest[needed - 1].surface_distance) return;
      int k = found < needed ? found++ : needed - 1;
      while (k > 0 && nearest[k - 1].surface_distance > o.surface_distance) {
        nearest[k] = nearest[k - 1];
        --k;
      }
      nearest[k] = o;
    };
    for (std::uint32_t w = 0; w < region_.walls.size(); ++w) {
      offer({true, w, region_.walls[w].distance(p)});
    }
    bool inside_particle = false;
    grid_.for_each_near(p, [&](std::uint32_t j) {
      const Object o{false, j, distance({false, j, 0.0}, p)};
      if (o.surface_distance < 0.0) inside_particle = true;
      offer(o);
    });
    if (inside_particle || found < needed) return false;

    // Newton on f_k(c, r) = dist_k(c) − r = 0, k = 1..D+1, from (P, smallest distance).
    Vec3 c = p;
    double r = nearest[0].surface_distance;
    const double tolerance = 1e-14 * spec_.max_radius;
    bool converged = false;
    for (int iteration = 0; iteration < 30; ++iteration) {
      double a[4][4], b[4];
      double residual = 0.0;
      for (int k = 0; k < needed; ++k) {
        const double f = distance(nearest[k], c) - r;
        residual = std::max(residual, std::abs(f));
        const Vec3 g = gradient(nearest[k], c);
        for (int d = 0; d < dim_; ++d) a[k][d] = g[d];
        a[k][dim_] = -1.0;
        b[k] = -f;
      }
      if (residual <= tolerance) {
        converged = true;
        break;
      }
      if (!solve_small(needed, a, b)) return false;
      for (int d = 0; d < dim_; ++d) c[d] += b[d];
      r += b[dim_];
      if (!std::isfinite(r) ||
          std::abs(c[0] - p[0]) + std::abs(c[1] - p[1]) + std::abs(c[2] - p[2]) >
              6.0 * spec_.max_radius) {
        return false;  // ran away from the hole around P
      }
    }
    if (!converged) return false;
    const double placed = std::min(r, spec_.max_radius) * (1.0 - spec_.tangency_margin);
    if (!(placed >= spec_.min_radius)) return false;
    if (!fits(c, placed)) return false;
    add(c, placed);
    return true;
  }

  const Region& region_;
  const PackingSpec& spec_;
  int dim_;
  detail::CellGrid grid_;
  std::mt19937_64 rng_;
  Packing packing_;
};

}  // namespace

Packing generate_packing(const Region& region, const PackingSpec& spec) {
  if (!(spec.min_radius > 0.0) || !std::isfinite(spec.min_radius)) {
    throw std::invalid_argument("packing: min_radius must be positive, got " +
                                std::to_string(spec.min_radius));
  }
  if (!(spec.max_radius >= spec.min_radius) || !std::isfinite(spec.max_radius)) {
    throw std::invalid_argument("packing: max_radius must be finite and >= min_radius, got " +
                                std::to_string(spec.max_radius));
  }
  if (region.dimension != 2 && region.dimension != 3) {
    throw std::invalid_argument("packing: region dimension must be 2 or 3");
  }
  if (!(region.measure > 0.0) || region.walls.empty()) {
    throw std::invalid_argument("packing: empty region");
  }
  if (!(spec.tangency_margin >= 0.0 && spec.tangency_margin < 1e-3)) {
    throw std::invalid_argument("packing: tangency_margin must lie in [0, 1e-3)");
  }
  return Generator(region, spec).run();
}

PackingStats packing_stats(const Packing& packing, const Region& region, double contact_tolerance,
                           double overlap_tolerance) {
  PackingStats s;
  s.particles = packing.size();
  if (packing.size() == 0) return s;
  double solid = 0.0, radius_sum = 0.0;
  s.min_radius = std::numeric_limits<double>::infinity();
  s.max_radius = 0.0;
  for (double r : packing.radius) {
    solid += particle_measure(packing.dimension, r);
    radius_sum += r;
    s.min_radius = std::min(s.min_radius, r);
    s.max_radius = std::max(s.max_radius, r);
  }
  s.solid_fraction = solid / region.measure;
  s.mean_radius = radius_sum / static_cast<double>(packing.size());
  // Every pair closer than the larger of the two tolerances; the overlap check needs pairs with
  // gap < 0, which find_close_pairs includes whatever its tolerance.
  const auto pairs = find_close_pairs(packing, std::max(contact_tolerance, 0.0));
  std::vector<std::uint32_t> contacts_of(packing.size(), 0);
  s.min_relative_gap = std::numeric_limits<double>::infinity();
  for (const ParticlePair& pr : pairs) {
    const double rmin = std::min(packing.radius[pr.i], packing.radius[pr.j]);
    s.min_relative_gap = std::min(s.min_relative_gap, pr.gap / rmin);
    if (pr.gap < -overlap_tolerance * rmin) ++s.overlaps;
    if (pr.gap <= contact_tolerance * rmin) {
      ++s.contacts;
      ++contacts_of[pr.i];
      ++contacts_of[pr.j];
    }
  }
  std::size_t connected = 0;
  for (std::uint32_t c : contacts_of) {
    if (c == 0)
      ++s.rattlers;
    else
      ++connected;
  }
  s.mean_coordination = 2.0 * static_cast<double>(s.contacts) / static_cast<double>(s.particles);
  s.mean_coordination_connected =
      connected > 0 ? 2.0 * static_cast<double>(s.contacts) / static_cast<double>(connected) : 0.0;
  return s;
}

}  // namespace ldem
