#include "time_step.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "lanes.hpp"

namespace ldem {
namespace {

// Below this many bars one thread does it all: a parallel region costs microseconds, a small
// network's product less.
constexpr std::size_t kParallelBars = 20000;
// How far ahead the product asks for a bar's column (4 KiB): the loads of the nodes' entries keep
// the hardware prefetcher from running far enough ahead in the bar stream on its own.
constexpr std::size_t kPrefetchBars = 128;

// Columns of 4 doubles per entry (a node's x, y, z and an unused lane, or a bar's direction and
// stiffness), 32-byte aligned: one entry is one lane vector of 4 (Lanes4).
class QuadColumn {
 public:
  // Room for `entries`, uninitialised: the first touch is the parallel loop that fills it.
  void allocate(std::size_t entries) {
    store_.reset(new double[4 * entries + 4]);
    const auto address = reinterpret_cast<std::uintptr_t>(store_.get());
    offset_ = (32 - address % 32) % 32 / sizeof(double);
  }
  double* data() { return store_.get() + offset_; }
  [[nodiscard]] const double* data() const { return store_.get() + offset_; }

 private:
  std::unique_ptr<double[]> store_;
  std::size_t offset_ = 0;
};

// What a product reads: per bar its nodes and (n_x, n_y, n_z, EA/L0), n the unit vector a→b; per
// node y = M^{-1/2}·v as (y_x, y_y, y_z, 0) and s = 1/√m.
struct ProductInputs {
  const std::uint32_t *node_a, *node_b;
  const double *bar, *y, *s;
};

[[gnu::always_inline]] inline Lanes4 load4(const double* q) {
  Lanes4 v;
  std::memcpy(&v, q, sizeof v);
  return v;
}
[[gnu::always_inline]] inline void store4(double* q, Lanes4 v) {
  std::memcpy(q, &v, sizeof v);
}

// The terms of every end of bars [begin, end), added in bar order: −f·n·s_a to end a, +f·n·s_b
// to end b, f = (EA/L0)·(n·(y_b − y_a)), in the serial loop's operations.  One bar's x, y, z are
// the lanes of one vector: each lane does the scalar operation of its component (no multiply-add
// is contracted in this build), the dot product adds (x + y) + z as the serial loop does, and the
// fourth lane carries values nobody reads.  A run of consecutive bars from one node a sums its
// terms to a in a register, from w_a as loaded at the run's start, and stores w_a once at its end:
// no other bar of the run writes w_a (a bar's two ends differ), so the subtractions are the serial
// loop's, without a store and reload per bar.
[[gnu::always_inline]] inline void product_terms(const ProductInputs& p, std::size_t begin,
                                                 std::size_t end, double* w) {
  // Local copies: the stores to w could otherwise alias p and reload it at every bar.
  const std::uint32_t *const node_a = p.node_a, *const node_b = p.node_b;
  const double *const bars = p.bar, *const y = p.y, *const s = p.s;
  std::size_t b = begin;
  while (b < end) {
    const std::size_t a = node_a[b];
    const Lanes4 ya = load4(y + 4 * a);
    const double sa = s[a];
    Lanes4 wa = load4(w + 4 * a);
    do {
      const std::size_t c = node_b[b];
      __builtin_prefetch(bars + 4 * std::min(b + kPrefetchBars, end));
      const Lanes4 bar = load4(bars + 4 * b);
      const Lanes4 e = (load4(y + 4 * c) - ya) * bar;
      const double f = bar[3] * ((e[0] + e[1]) + e[2]);
      const Lanes4 fn = f * bar;
      wa -= fn * sa;
      store4(w + 4 * c, load4(w + 4 * c) + fn * s[c]);
      ++b;
    } while (b < end && node_a[b] == a);
    store4(w + 4 * a, wa);
  }
}

// product_terms for each lane set of lanes.hpp: 4-lane vectors are one AVX register, two SSE2
// ones; AVX-512 runs the AVX code (one bar is 4 lanes).  The same bits whichever runs.
void product_terms_sse2(const ProductInputs& p, std::size_t begin, std::size_t end, double* w) {
  product_terms(p, begin, end, w);
}
#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx"))) void product_terms_avx(const ProductInputs& p, std::size_t begin,
                                                      std::size_t end, double* w) {
  product_terms(p, begin, end, w);
}
#else
void product_terms_avx(const ProductInputs& p, std::size_t begin, std::size_t end, double* w) {
  product_terms(p, begin, end, w);
}
#endif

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
  OrderedProduct(const Network& net, const std::vector<double>& inv_sqrt_m, LaneSet lanes)
      : net_(net), inv_sqrt_m_(inv_sqrt_m), lanes_(lanes) {
    const Bars& bars = net.bars;
    first_mirror_ = net.first_mirror_bar();
    const std::size_t slabs = bars.slab_count();
    const bool parallel = first_mirror_ >= kParallelBars && slabs >= 2;
    bar_.allocate(first_mirror_);
    double* const q = bar_.data();
    const auto& X = net.nodes;
#pragma omp parallel for schedule(static) if (parallel)
    for (std::size_t b = 0; b < first_mirror_; ++b) {
      const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
      const double dx = X.x[c] - X.x[a], dy = X.y[c] - X.y[a], dz = X.z[c] - X.z[a];
      const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
      q[4 * b] = dx / l;
      q[4 * b + 1] = dy / l;
      q[4 * b + 2] = dz / l;
      q[4 * b + 3] = bars.stiffness[b] / bars.rest_length[b];
    }
    y_.allocate(X.size());  // every lane written by each apply
    w_.allocate(X.size());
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

  // v as the next product's input: y = M^{-1/2}·v (the same products v_i·s_node the serial loop
  // forms at each bar end) and w = 0.
  void set_input(const std::vector<double>& v) {
    double* const y = y_.data();
    const double* const vp = v.data();
    const double* const s = inv_sqrt_m_.data();
    const std::size_t n = net_.nodes.size();
#pragma omp parallel for schedule(static) if (parallel_)
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t d = 0; d < 3; ++d) y[4 * i + d] = vp[3 * i + d] * s[i];
      clear_entry(i);
    }
  }
  // v = w·scale (w the last product, entry 3i + d at [4i + d]), then set_input(v), in one pass.
  void scale_into_input(double scale, std::vector<double>& v) {
    double* const y = y_.data();
    const double* const wp = w_.data();
    double* const vp = v.data();
    const double* const s = inv_sqrt_m_.data();
    const std::size_t n = net_.nodes.size();
#pragma omp parallel for schedule(static) if (parallel_)
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t d = 0; d < 3; ++d) {
        vp[3 * i + d] = wp[4 * i + d] * scale;
        y[4 * i + d] = vp[3 * i + d] * s[i];
      }
      clear_entry(i);
    }
  }

  // w = A·v for the v of the last set_input or scale_into_input, returned as (w_x, w_y, w_z,
  // unused) per node: entry 3i + d of w is [4i + d].
  const double* apply(const std::vector<double>& v) {
    const Bars& bars = net_.bars;
    double* const wp = w_.data();
    const double* const vp = v.data();
    const double* const s = inv_sqrt_m_.data();
    // A mirror bar is a spring of stiffness EA/L0 from its node's normal component to the plane.
    for (std::size_t b = first_mirror_; b < bars.size(); ++b) {
      const std::size_t node = bars.node_a[b], axis = net_.mirror_axis[b - first_mirror_];
      wp[4 * node + axis] +=
          bars.stiffness[b] / bars.rest_length[b] * vp[3 * node + axis] * (s[node] * s[node]);
    }
    if (!parallel_) {
      all_terms(0, first_mirror_);
      return wp;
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
      // Its first slab without the terms the chunk before adds (none before chunk 0).
      if (c == 0) {
        all_terms(bars.slab_begin[first], bars.slab_begin[first + 1]);
      } else {
        bar_terms(bars.slab_begin[first], bars.slab_begin[first + 1],
                  static_cast<std::uint32_t>(first));
      }
      all_terms(bars.slab_begin[first + 1], bars.slab_begin[next]);
      // The terms the next chunk's first slab left out: only those to nodes it shares with ours.
      if (next < slabs) {
        bar_terms(bars.slab_begin[next], bars.slab_begin[next + 1],
                  kOnlyBefore | static_cast<std::uint32_t>(next));
      }
    }
    return wp;
  }

 private:
  void clear_entry(std::size_t i) {
    y_.data()[4 * i + 3] = 0.0;
    for (std::size_t d = 0; d < 4; ++d) w_.data()[4 * i + d] = 0.0;
  }

  void all_terms(std::size_t begin, std::size_t end) {
    const ProductInputs p{net_.bars.node_a.data(), net_.bars.node_b.data(), bar_.data(), y_.data(),
                          inv_sqrt_m_.data()};
    if (lanes_ == LaneSet::sse2) {
      product_terms_sse2(p, begin, end, w_.data());
    } else {
      product_terms_avx(p, begin, end, w_.data());
    }
  }

  // Which ends of a bar get their terms: those whose node's first slab is not before slab `mode`
  // (mode < kOnlyBefore), or only those whose node's first slab is before slab
  // `mode − kOnlyBefore`.
  static constexpr std::uint32_t kOnlyBefore = 0x80000000u;

  // The terms of bars [begin, end) to the ends that `mode` selects, as the serial loop adds them:
  // −f·n·s_a to end a, +f·n·s_b to end b, with f = (EA/L0)·(n·(y_b − y_a)).
  void bar_terms(std::size_t begin, std::size_t end, std::uint32_t mode) {
    const std::uint32_t* const na = net_.bars.node_a.data();
    const std::uint32_t* const nb = net_.bars.node_b.data();
    const double* const q = bar_.data();
    const double* const y = y_.data();
    double* const w = w_.data();
    const double* const s = inv_sqrt_m_.data();
    const std::uint32_t* const first = first_slab_.data();
    const bool only_before = (mode & kOnlyBefore) != 0;
    const std::uint32_t slab = mode & ~kOnlyBefore;
    for (std::size_t b = begin; b < end; ++b) {
      const std::size_t a = na[b], c = nb[b];
      const bool to_a = (first[a] < slab) == only_before;
      const bool to_c = (first[c] < slab) == only_before;
      if (!to_a && !to_c) continue;
      const double ux = q[4 * b], uy = q[4 * b + 1], uz = q[4 * b + 2];
      const double rel = (y[4 * c] - y[4 * a]) * ux + (y[4 * c + 1] - y[4 * a + 1]) * uy +
                         (y[4 * c + 2] - y[4 * a + 2]) * uz;
      const double f = q[4 * b + 3] * rel;
      const double fx = f * ux, fy = f * uy, fz = f * uz;
      if (to_a) {
        const double sa = s[a];
        w[4 * a] -= fx * sa;
        w[4 * a + 1] -= fy * sa;
        w[4 * a + 2] -= fz * sa;
      }
      if (to_c) {
        const double sc = s[c];
        w[4 * c] += fx * sc;
        w[4 * c + 1] += fy * sc;
        w[4 * c + 2] += fz * sc;
      }
    }
  }

  const Network& net_;
  const std::vector<double>& inv_sqrt_m_;
  LaneSet lanes_;
  std::size_t first_mirror_ = 0;
  bool parallel_ = false;
  QuadColumn bar_;    // per bar (n_x, n_y, n_z, EA/L0)
  QuadColumn y_, w_;  // per node
  std::vector<std::uint32_t> first_slab_;
};

}  // namespace

// Power iteration on the symmetric A = M^{-1/2}·K·M^{-1/2} (same eigenvalues as M⁻¹K), K the
// tangent stiffness of the intact bars: bar b contributes (EA/L0)·n nᵀ between its two nodes.
// The sums over all entries (Rayleigh quotient, norm) run serially in index order: their value,
// and so Δt, does not depend on the thread count.
CriticalStep critical_time_step(const Network& net, double damping, int max_iterations,
                                double tolerance) {
  return critical_time_step(net, damping, max_iterations, tolerance, lane_set());
}

CriticalStep critical_time_step(const Network& net, double damping, int max_iterations,
                                double tolerance, LaneSet lanes) {
  const std::size_t n = net.nodes.size();
  const bool parallel = net.bars.size() >= kParallelBars;
  std::vector<double> inv_sqrt_m(n);
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t i = 0; i < n; ++i) inv_sqrt_m[i] = 1.0 / std::sqrt(net.nodes.mass[i]);
  OrderedProduct product(net, inv_sqrt_m, lanes);
  // Start from a deterministic vector rich in the highest (checkerboard-like) modes.
  std::vector<double> v(3 * n);
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t i = 0; i < 3 * n; ++i) {
    const std::size_t h = (i * 2654435761u) % 1000u;
    v[i] = (i % 2 == 0 ? 1.0 : -1.0) * (0.5 + 0.001 * static_cast<double>(h));
  }
  double s0 = 0.0;
  for (double e : v) s0 += e * e;
  const double inv0 = 1.0 / std::sqrt(s0);
#pragma omp parallel for schedule(static) if (parallel)
  for (std::size_t i = 0; i < 3 * n; ++i) v[i] *= inv0;
  CriticalStep out;
  double lambda = 0.0;
  product.set_input(v);
  for (int it = 1; it <= max_iterations; ++it) {
    const double* const w = product.apply(v);  // entry 3i + d at [4i + d]
    // Rayleigh quotient vᵀAv (v normalised) and |Av|², two independent chains in one pass.
    double rq = 0.0, norm2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t d = 0; d < 3; ++d) {
        rq += v[3 * i + d] * w[4 * i + d];
        norm2 += w[4 * i + d] * w[4 * i + d];
      }
    }
    // The next v is Av normalised, and the next product's input.
    product.scale_into_input(1.0 / std::sqrt(norm2), v);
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
