#pragma once
// The rotational half of the central-difference step (simulation.hpp), for a force model with
// rotations: per particle (scalar inertia I, so Euler's equations reduce to I·ω̇ = M with no
// gyroscopic term, and the rotations integrate exactly like the translations)
//
//   ω_{n+1/2} = [(1 − D_f·Δt/2)·ω_{n−1/2} + Δt·M_n/I] / (1 + D_f·Δt/2)   (same damping D_f)
//   q_{n+1}   = exp(½·ω_{n+1/2}·Δt) ⊗ q_n                               (exact exponential map,
//                                                                        rotation.hpp)
//
// and the ledger's products I|ω−|², I ω−·ω+, I|ω+|² added in node order.
#include <array>
#include <cstddef>

namespace ldem {

struct RotationStep {
  const double *wx, *wy, *wz, *mx, *my, *mz, *inv_inertia, *inertia;
  double *wnx, *wny, *wnz, *qw, *qx, *qy, *qz;
  double dt, keep, inv_gain;  // Δt, 1 − D_f·Δt/2, 1/(1 + D_f·Δt/2)
  bool planar, commit;        // planar: ω_x = ω_y = 0; commit: q advances
};

// Particles [lo, hi): ω_{n+1/2} into wn*, q on commit; returns Σ I|ω−|², Σ I ω−·ω+, Σ I|ω+|².
// Several particles per lane group (lanes.hpp) with the scalar operations in the scalar order:
// the same bits whichever lane set runs.
std::array<double, 3> advance_rotations(const RotationStep& step, std::size_t lo, std::size_t hi);

}  // namespace ldem
