#include "time_step.hpp"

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
// The slabs (network.hpp) make it parallel.  A node is touched by the bars of at most two
// adjacent slabs s, s+1, and the serial order adds slab s's terms first.  Phase 1 runs the even
// slabs in parallel; phase 2 the odd ones.  Where the right slab of the pair is even (phase 1) it
// would add its terms first, so phase 1 defers them: an even slab s skips its terms to nodes that
// slab s−1 also touches, and the thread that runs slab s−1 in phase 2 adds them right after slab
// s−1's own, recomputed from the same inputs (the same value), in index order.  Those nodes are
// touched by no other slab, so no two threads write one entry.
class OrderedProduct {
 public:
  OrderedProduct(const Network& net, const std::vector<double>& inv_sqrt_m)
      : net_(net), inv_sqrt_m_(inv_sqrt_m) {
    const Bars& bars = net.bars;
    first_mirror_ = net.first_mirror_bar();
    const std::size_t slabs = bars.slab_count();
    const bool parallel = first_mirror_ >= kParallelBars && slabs >= 3;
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
    // First slab of each node's bars; then, per even slab, its bars with an end whose first slab
    // is the one before (bit 0: end a, bit 1: end b).
    std::vector<std::uint32_t> first_slab(X.size(), std::numeric_limits<std::uint32_t>::max());
    for (std::size_t s = 0; s < slabs; ++s)
      for (std::size_t b = bars.slab_begin[s]; b < bars.slab_begin[s + 1]; ++b) {
        const auto ss = static_cast<std::uint32_t>(s);
        first_slab[bars.node_a[b]] = std::min(first_slab[bars.node_a[b]], ss);
        first_slab[bars.node_b[b]] = std::min(first_slab[bars.node_b[b]], ss);
      }
    deferred_mask_.assign(first_mirror_, 0);
    deferred_.resize(slabs);
#pragma omp parallel for schedule(dynamic, 1)
    for (std::size_t s = 2; s < slabs; s += 2) {
      for (std::size_t b = bars.slab_begin[s]; b < bars.slab_begin[s + 1]; ++b) {
        const std::uint8_t m = static_cast<std::uint8_t>((first_slab[bars.node_a[b]] < s ? 1 : 0) |
                                                         (first_slab[bars.node_b[b]] < s ? 2 : 0));
        deferred_mask_[b] = m;
        if (m != 0) deferred_[s].push_back(b);
      }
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
      bar_terms<false>(0, first_mirror_, wp);
      return;
    }
    const std::size_t slabs = bars.slab_count();
#pragma omp parallel
    {
#pragma omp for schedule(dynamic, 1)
      for (std::size_t s2 = 0; s2 < slabs; s2 += 2) {
        bar_terms<true>(bars.slab_begin[s2], bars.slab_begin[s2 + 1], wp);
      }
#pragma omp for schedule(dynamic, 1)
      for (std::size_t s1 = 1; s1 < slabs; s1 += 2) {
        bar_terms<false>(bars.slab_begin[s1], bars.slab_begin[s1 + 1], wp);
        if (s1 + 1 < slabs) deferred_terms(deferred_[s1 + 1], wp);
      }
    }
  }

 private:
  // The terms of bar b, as the serial loop adds them: −f·n·s_a to end a, +f·n·s_b to end b, with
  // f = (EA/L0)·n·(y_b − y_a).  kSkipDeferred leaves out the ends deferred_mask_ marks.
  template <bool kSkipDeferred>
  void bar_terms(std::size_t begin, std::size_t end, double* w) const {
    const std::uint32_t* const na = net_.bars.node_a.data();
    const std::uint32_t* const nb = net_.bars.node_b.data();
    const double* const k = k_.data();
    const double *const ux = ux_.data(), *const uy = uy_.data(), *const uz = uz_.data();
    const std::uint8_t* const mask = deferred_mask_.data();
    const double* const y = y_.data();
    const double* const s = inv_sqrt_m_.data();
    for (std::size_t b = begin; b < end; ++b) {
      const std::size_t a = na[b], c = nb[b];
      const double rel = (y[3 * c] - y[3 * a]) * ux[b] + (y[3 * c + 1] - y[3 * a + 1]) * uy[b] +
                         (y[3 * c + 2] - y[3 * a + 2]) * uz[b];
      const double f = k[b] * rel;
      const double fx = f * ux[b], fy = f * uy[b], fz = f * uz[b];
      const unsigned skip = kSkipDeferred ? mask[b] : 0u;
      if (!(skip & 1u)) {
        const double sa = s[a];
        w[3 * a] -= fx * sa;
        w[3 * a + 1] -= fy * sa;
        w[3 * a + 2] -= fz * sa;
      }
      if (!(skip & 2u)) {
        const double sc = s[c];
        w[3 * c] += fx * sc;
        w[3 * c + 1] += fy * sc;
        w[3 * c + 2] += fz * sc;
      }
    }
  }
  // The deferred ends of an even slab's bars, in index order.
  void deferred_terms(const std::vector<std::size_t>& list, double* w) const {
    const std::uint32_t* const na = net_.bars.node_a.data();
    const std::uint32_t* const nb = net_.bars.node_b.data();
    const double* const y = y_.data();
    const double* const s = inv_sqrt_m_.data();
    for (std::size_t b : list) {
      const std::size_t a = na[b], c = nb[b];
      const double rel = (y[3 * c] - y[3 * a]) * ux_[b] + (y[3 * c + 1] - y[3 * a + 1]) * uy_[b] +
                         (y[3 * c + 2] - y[3 * a + 2]) * uz_[b];
      const double f = k_[b] * rel;
      const double fx = f * ux_[b], fy = f * uy_[b], fz = f * uz_[b];
      if (deferred_mask_[b] & 1u) {
        const double sa = s[a];
        w[3 * a] -= fx * sa;
        w[3 * a + 1] -= fy * sa;
        w[3 * a + 2] -= fz * sa;
      }
      if (deferred_mask_[b] & 2u) {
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
  std::vector<std::uint8_t> deferred_mask_;
  std::vector<std::vector<std::size_t>> deferred_;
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
