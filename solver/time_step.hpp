#pragma once
// Critical time step of the model as built [docs/theory.md §3]:
//   Δt_crit = (2/ω_max)·(√(1 + ξ²) − ξ),  ξ = D_f/(2·ω_max)   (mass-proportional damping)
// with ω_max² the largest eigenvalue of M⁻¹K for the intact tangent stiffness, by power iteration
// (this covers graded fields and boundary masses; constraints only lower ω_max, so the free
// network gives a safe bound).
#include "../network/network.hpp"

namespace ldem {

struct CriticalStep {
  double omega_max = 0.0;  // [rad/s]
  double time_step = 0.0;  // [s]
  int iterations = 0;
};

CriticalStep critical_time_step(const Network& net, double damping, int max_iterations = 2000,
                                double tolerance = 1e-8);

enum class LaneSet;  // solver/lanes.hpp
// critical_time_step with the product's lane width given rather than lane_set()'s, for the tests
// that hold every width to the serial iteration: the result's bits do not depend on it.
CriticalStep critical_time_step(const Network& net, double damping, int max_iterations,
                                double tolerance, LaneSet lanes);

}  // namespace ldem
