#pragma once
// The critical time step's power iteration as it stood before it was parallelised
// (solver/time_step.cpp): mirror bars, then every bar by index, scattered into w; sums in index
// order.  Not used by a run: it is the reference the parallel one must match bit for bit
// (tests/solver/time_step_test.cpp) and the "before" of bench/setup_bench, kept next to the code it
// checks so that both the tests and the benchmarks can include it.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "time_step.hpp"

namespace ldem::reference {

inline CriticalStep serial_critical_time_step(const Network& net, double damping) {
  const std::size_t n = net.nodes.size();
  const Bars& bars = net.bars;
  std::vector<double> inv_sqrt_m(n);
  for (std::size_t i = 0; i < n; ++i) inv_sqrt_m[i] = 1.0 / std::sqrt(net.nodes.mass[i]);
  const std::size_t first_mirror = net.first_mirror_bar();
  std::vector<double> k(first_mirror), ux(first_mirror), uy(first_mirror), uz(first_mirror);
  for (std::size_t b = 0; b < first_mirror; ++b) {
    const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
    const double dx = net.nodes.x[c] - net.nodes.x[a], dy = net.nodes.y[c] - net.nodes.y[a],
                 dz = net.nodes.z[c] - net.nodes.z[a];
    const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
    k[b] = bars.stiffness[b] / bars.rest_length[b];
    ux[b] = dx / l;
    uy[b] = dy / l;
    uz[b] = dz / l;
  }
  std::vector<double> v(3 * n), w(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    const std::size_t h = (i * 2654435761u) % 1000u;
    v[i] = (i % 2 == 0 ? 1.0 : -1.0) * (0.5 + 0.001 * static_cast<double>(h));
  }
  auto normalise = [&](std::vector<double>& u) {
    double s = 0.0;
    for (double e : u) s += e * e;
    const double inv = 1.0 / std::sqrt(s);
    for (double& e : u) e *= inv;
  };
  normalise(v);
  CriticalStep out;
  double lambda = 0.0;
  for (int it = 1; it <= 2000; ++it) {
    std::fill(w.begin(), w.end(), 0.0);
    for (std::size_t b = first_mirror; b < bars.size(); ++b) {
      const std::size_t dof = 3 * bars.node_a[b] + net.mirror_axis[b - first_mirror];
      w[dof] += bars.stiffness[b] / bars.rest_length[b] * v[dof] *
                (inv_sqrt_m[bars.node_a[b]] * inv_sqrt_m[bars.node_a[b]]);
    }
    for (std::size_t b = 0; b < first_mirror; ++b) {
      const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
      const double sa = inv_sqrt_m[a], sc = inv_sqrt_m[c];
      const double rel = (v[3 * c] * sc - v[3 * a] * sa) * ux[b] +
                         (v[3 * c + 1] * sc - v[3 * a + 1] * sa) * uy[b] +
                         (v[3 * c + 2] * sc - v[3 * a + 2] * sa) * uz[b];
      const double f = k[b] * rel;
      w[3 * a] -= f * ux[b] * sa;
      w[3 * a + 1] -= f * uy[b] * sa;
      w[3 * a + 2] -= f * uz[b] * sa;
      w[3 * c] += f * ux[b] * sc;
      w[3 * c + 1] += f * uy[b] * sc;
      w[3 * c + 2] += f * uz[b] * sc;
    }
    double rq = 0.0;
    for (std::size_t i = 0; i < 3 * n; ++i) rq += v[i] * w[i];
    v.swap(w);
    normalise(v);
    out.iterations = it;
    const bool converged = it > 20 && std::abs(rq - lambda) <= 1e-8 * rq;
    lambda = rq;
    if (converged) break;
  }
  out.omega_max = std::sqrt(lambda);
  const double xi = damping / (2.0 * out.omega_max);
  out.time_step = 2.0 / out.omega_max * (std::sqrt(1.0 + xi * xi) - xi);
  return out;
}

}  // namespace ldem::reference
