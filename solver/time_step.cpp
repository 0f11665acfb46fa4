#include "time_step.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace ldem {
namespace {

// Below this many bars one thread does it all: a parallel region costs microseconds, a small
// network's product less.
constexpr std::size_t kParallelBars = 20000;

// The product w = A·v in the order of the serial loop "mirror bars, then every other bar by
// index", so that each entry of w receives the same additions in the same order whatever the
// thread count: the power iteration's ω, and so Δt, are bit-identical to the serial one.
//
// The slabs (network.hpp) make it parallel.  Bars are stored slab after slab, and a node is
// touched by the bars of at most two adjacent slabs.  The product runs in chunks of consecutive
// slabs, one per thread, each in index order.  Only the nodes shared by the last slab of one chunk
// and the first slab of the next are written by two chunks; the serial order adds the earlier
// chunk's terms first.  So a chunk skips, in its first slab, the terms to nodes whose first slab
// lies before it, and the chunk before adds them once it has done its own, recomputed from the
// same inputs (the same values) in index order.  Those nodes are touched by no other slab: no
// two threads write one entry, and no thread waits for another.
class OrderedProduct {
 public:
  OrderedProduct(const Network& net, const std::vector<double>& inv_sqrt_m)
      : net_(net), inv_sqrt_m_(inv_sqrt_m) {
    const Bars& bars = net.bars;
    first_mirror_ = net.first_mirror_bar();
    const std::size_t slabs = bars.slab_count();
    const bool parallel = first_mirror_ >= kParallelBars && slabs >= 2;
    k_.resize(first_mirror_);
    ux_.resize(first_mirror_);
    uy_.resize(first_mirror_);
    uz_.resize(first_mirror_);
    const auto& X = net.nodes;
#pragma omp parallel for schedule(static) if (parallel)
    for (std::size_t b = 0; b < first_mirror_; ++b) {
      const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
      const double dx = X.x[c] - X.x[a], dy = X.y[c] - X.y[a], dz = X.z[c] - X.z[a];
      const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
      k_[b] = bars.stiffness[b] / bars.rest_length[b];
      ux_[b] = dx / l;
      uy_[b] = dy / l;
      uz_[b] = dz / l;
    }
    if (!parallel) return;
    // The first slab whose bars touch each node (slabs are stored in order: the first seen).
    first_slab_.assign(X.size(), std::numeric_limits<std::uint32_t>::max());
    for (std::size_t sl = slabs; sl-- > 0;)
      for (std::size_t b = bars.slab_begin[sl]; b < bars.slab_begin[sl + 1]; ++b) {
        first_slab_[bars.node_a[b]] = static_cast<std::uint32_t>(sl);
        first_slab_[bars.node_b[b]] = static_cast<std::uint32_t>(sl);
      }
    parallel_ = true;
  }

  void apply(const std::vector<double>& v, std::vector<double>& w) {
    const Bars& bars = net_.bars;
    const std::size_t n3 = w.size();
    // y = M^{-1/2}·v: the same products v_i·s_node the serial loop forms at each bar end.
    y_.resize(n3);
    double* const y = y_.data();
    double* const wp = w.data();
    const double* const vp = v.data();
    const double* const s = inv_sqrt_m_.data();
#pragma omp parallel for schedule(static) if (parallel_)
    for (std::size_t i = 0; i < n3; ++i) {
      wp[i] = 0.0;
      y[i] = vp[i] * s[i / 3];
    }
    // A mirror bar is a spring of stiffness EA/L0 from its node's normal component to the plane.
    for (std::size_t b = first_mirror_; b < bars.size(); ++b) {
      const std::size_t dof = 3 * bars.node_a[b] + net_.mirror_axis[b - first_mirror_];
      wp[dof] += bars.stiffness[b] / bars.rest_length[b] * vp[dof] *
                 (s[bars.node_a[b]] * s[bars.node_a[b]]);
    }
    if (!parallel_) {
      bar_terms(0, first_mirror_, kAllEnds, wp);
      return;
    }
    // Chunk c: slabs [start[c], start[c+1]), about first_mirror_/chunks bars each, none empty.
    const std::size_t slabs = bars.slab_count();
    const std::size_t chunks =
        std::min<std::size_t>(static_cast<std::size_t>(std::max(1, omp_get_max_threads())), slabs);
    std::vector<std::size_t> start(chunks + 1, slabs);
    start[0] = 0;
    for (std::size_t c = 1; c < chunks; ++c) {
      const std::size_t target = first_mirror_ / chunks * c;
      std::size_t sl = static_cast<std::size_t>(
          std::lower_bound(bars.slab_begin.begin(), bars.slab_begin.end() - 1, target) -
          bars.slab_begin.begin());
      start[c] = std::clamp(sl, start[c - 1] + 1, slabs - (chunks - c));
    }
#pragma omp parallel for schedule(static, 1)
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::size_t first = start[c], next = start[c + 1];
      const auto lead = static_cast<std::uint32_t>(first);
      // Its first slab without the terms the chunk before adds (none before chunk 0).
      bar_terms(bars.slab_begin[first], bars.slab_begin[first + 1], c == 0 ? kAllEnds : lead, wp);
      bar_terms(bars.slab_begin[first + 1], bars.slab_begin[next], kAllEnds, wp);
      // The terms the next chunk's first slab left out: only those to nodes it shares with ours.
      if (next < slabs) {
        bar_terms(bars.slab_begin[next], bars.slab_begin[next + 1],
                  kOnlyBefore | static_cast<std::uint32_t>(next), wp);
      }
    }
  }

 private:
  // Which ends of a bar get their terms: all; those whose node's first slab is not before slab
  // `mode` (mode < kOnlyBefore); or only those whose node's first slab is before slab
  // `mode − kOnlyBefore`.
  static constexpr std::uint32_t kAllEnds = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint32_t kOnlyBefore = 0x80000000u;

  // The terms of bars [begin, end), as the serial loop adds them: −f·n·s_a to end a, +f·n·s_b to
  // end b, with f = (EA/L0)·n·(y_b − y_a).
  void bar_terms(std::size_t begin, std::size_t end, std::uint32_t mode, double* w) const {
    const std::uint32_t* const na = net_.bars.node_a.data();
    const std::uint32_t* const nb = net_.bars.node_b.data();
    const double* const k = k_.data();
    const double *const ux = ux_.data(), *const uy = uy_.data(), *const uz = uz_.data();
    const double* const y = y_.data();
    const double* const s = inv_sqrt_m_.data();
    const std::uint32_t* const first = first_slab_.data();
    const bool all = mode == kAllEnds;
    const bool only_before = !all && (mode & kOnlyBefore) != 0;
    const std::uint32_t slab = mode & ~kOnlyBefore;
    for (std::size_t b = begin; b < end; ++b) {
      const std::size_t a = na[b], c = nb[b];
      bool to_a = true, to_c = true;
      if (!all) {
        to_a = (first[a] < slab) == only_before;
        to_c = (first[c] < slab) == only_before;
        if (!to_a && !to_c) continue;
      }
      const double rel = (y[3 * c] - y[3 * a]) * ux[b] + (y[3 * c + 1] - y[3 * a + 1]) * uy[b] +
                         (y[3 * c + 2] - y[3 * a + 2]) * uz[b];
      const double f = k[b] * rel;
      const double fx = f * ux[b], fy = f * uy[b], fz = f * uz[b];
      if (to_a) {
        const double sa = s[a];
        w[3 * a] -= fx * sa;
        w[3 * a + 1] -= fy * sa;
        w[3 * a + 2] -= fz * sa;
      }
      if (to_c) {
        const double sc = s[c];
        w[3 * c] += fx * sc;
        w[3 * c + 1] += fy * sc;
        w[3 * c + 2] += fz * sc;
      }
    }
  }

  const Network& net_;
  const std::vector<double>& inv_sqrt_m_;
  std::size_t first_mirror_ = 0;
  bool parallel_ = false;
  std::vector<double> k_, ux_, uy_, uz_;
  std::vector<std::uint32_t> first_slab_;
  std::vector<double> y_;
};

}  // namespace

// Power iteration on the symmetric A = M^{-1/2}·K·M^{-1/2} (same eigenvalues as M⁻¹K), K the
// tangent stiffness of the intact bars: bar b contributes (EA/L0)·n nᵀ between its two nodes.
// The sums over all entries (Rayleigh quotient, norm) run serially in index order: their value,
// and so Δt, does not depend on the thread count.
CriticalStep critical_time_step(const Network& net, double damping, int max_iterations,
                                double tolerance) {
  const std::size_t n = net.nodes.size();
  const bool parallel = net.bars.size() >= kParallelBars;
  std::vector<double> inv_sqrt_m(n);
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t i = 0; i < n; ++i) inv_sqrt_m[i] = 1.0 / std::sqrt(net.nodes.mass[i]);
  OrderedProduct product(net, inv_sqrt_m);
  // Start from a deterministic vector rich in the highest (checkerboard-like) modes.
  std::vector<double> v(3 * n), w(3 * n);
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t i = 0; i < 3 * n; ++i) {
    const std::size_t h = (i * 2654435761u) % 1000u;
    v[i] = (i % 2 == 0 ? 1.0 : -1.0) * (0.5 + 0.001 * static_cast<double>(h));
  }
  auto scale = [&](std::vector<double>& u, double sum_of_squares) {
    const double inv = 1.0 / std::sqrt(sum_of_squares);
    const std::size_t m = u.size();
#pragma omp parallel for schedule(static) if (parallel)
    for (std::size_t i = 0; i < m; ++i) u[i] *= inv;
  };
  double s0 = 0.0;
  for (double e : v) s0 += e * e;
  scale(v, s0);
  CriticalStep out;
  double lambda = 0.0;
  for (int it = 1; it <= max_iterations; ++it) {
    product.apply(v, w);
    // Rayleigh quotient vᵀAv (v normalised) and |Av|², two independent chains in one pass.
    double rq = 0.0, norm2 = 0.0;
    for (std::size_t i = 0; i < 3 * n; ++i) {
      rq += v[i] * w[i];
      norm2 += w[i] * w[i];
    }
    v.swap(w);
    scale(v, norm2);
    out.iterations = it;
    const bool converged = it > 20 && std::abs(rq - lambda) <= tolerance * rq;
    lambda = rq;
    if (converged) break;
  }
  out.omega_max = std::sqrt(lambda);
  const double xi = damping / (2.0 * out.omega_max);
  out.time_step = 2.0 / out.omega_max * (std::sqrt(1.0 + xi * xi) - xi);
  return out;
}

}  // namespace ldem
