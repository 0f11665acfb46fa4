#pragma once
// Rocha's bilinear bar law (Rocha 1989, after Hillerborg 1976), as used in the lattice
// discrete element method [seed 001 §2.1, Fig. 2; theory sheet §2].
//
//   strain     ε = (l − L0) / L0, engineering strain of the *current* bar length.
//   compression (ε ≤ 0):  F = EA·ε, always, also after the bar has failed in tension.
//   tension envelope:     F = EA·ε                              for 0 ≤ ε ≤ ε_p
//                         F = EA·ε_p·(ε_r − ε)/(ε_r − ε_p)       for ε_p < ε < ε_r
//                         F = 0                                  for ε ≥ ε_r (broken for good)
//   unloading/reloading:  on the secant to the origin from the largest strain reached,
//                         F = ε·F_env(ε_max)/ε_max for 0 ≤ ε < ε_max.
//
// Units: EA in N, strains dimensionless, L0 in m, force in N, energies in J.
// State: one double per bar, the largest tensile strain reached (ε_max ≥ 0); the bar is broken
// when ε_max ≥ ε_r.  Energy to break a bar: ½·EA·ε_p·ε_r·L0 (the envelope's area times L0).
//
// Softening shape (optional, the `softening_shape` effect of the measured-data loop): a kink in
// the softening branch, Petersson's bilinear softening (Petersson 1981; Hillerborg's fictitious
// crack with σ(w) bilinear), at force ψ·F_p and at the fraction r of the softening range:
//   ε_k = ε_p + r·(ε_r − ε_p),  F(ε_k) = ψ·EA·ε_p,
//   F = EA·ε_p·[(ε_k − ε) + ψ·(ε − ε_p)]/(ε_k − ε_p)   for ε_p < ε ≤ ε_k
//   F = ψ·EA·ε_p·(ε_r − ε)/(ε_r − ε_k)                 for ε_k < ε < ε_r
// Area under the envelope: ½·EA·ε_p·[ε_p + (ε_r − ε_p)·(r + ψ)].  The default r = 1, ψ = 0 puts
// the kink at ε_r with zero force: the linear law, evaluated by the same operations as before.
// `bilinear_ultimate_strain` gives the ε_r that keeps a linear law's fracture energy.
//
// This header is the one place the law lives: the hot bar loop calls `force` below, and the
// energy ledger calls `stored_energy` and `dissipated_energy`, so force, energy and state
// always move together.
#include <algorithm>
#include <cmath>

namespace ldem {

struct RochaBilinear {
  double stiffness = 0.0;         // EA [N]
  double peak_strain = 0.0;       // ε_p: strain at the peak tensile force EA·ε_p
  double ultimate_strain = 0.0;   // ε_r = k_r·ε_p: strain at which the force reaches zero
  double kink_position = 1.0;     // r in (0, 1]: the kink at ε_p + r·(ε_r − ε_p)
  double kink_force_ratio = 0.0;  // ψ in [0, 1): force at the kink / peak force

  [[nodiscard]] constexpr double kink_strain() const {
    return kink_position >= 1.0 ? ultimate_strain
                                : peak_strain + kink_position * (ultimate_strain - peak_strain);
  }

  // Largest strain reached → tensile force on the envelope.
  [[nodiscard]] constexpr double envelope_force(double strain) const {
    if (strain <= peak_strain) return stiffness * strain;
    if (strain >= ultimate_strain) return 0.0;
    const double peak_force = stiffness * peak_strain;
    const double ek = kink_strain();
    if (strain <= ek) {
      const double linear = peak_force * (ek - strain) / (ek - peak_strain);
      if (kink_force_ratio == 0.0) return linear;
      return linear + kink_force_ratio * peak_force * (strain - peak_strain) / (ek - peak_strain);
    }
    return kink_force_ratio * peak_force * (ultimate_strain - strain) / (ultimate_strain - ek);
  }

  // Axial force for the current strain; updates the history variable ε_max in place.
  // Branch-light on purpose: this is the inner loop of every time step.
  [[nodiscard]] double force(double strain, double& max_strain) const {
    max_strain = std::max(max_strain, strain);
    // An undamaged bar is linear in tension and compression alike; testing the history first
    // keeps the branch predictable where strains change sign behind a wave (measured 2.3× on the
    // bar loop in that regime, bench/README.md).
    if (max_strain <= peak_strain) return stiffness * strain;
    if (strain <= 0.0) return stiffness * strain;
    // Secant to the origin from (ε_max, F_env(ε_max)); zero once ε_max ≥ ε_r.
    return strain * envelope_force(max_strain) / max_strain;
  }

  // Secant stiffness ratio 1 − damage, from the history variable alone.
  [[nodiscard]] constexpr double integrity(double max_strain) const {
    if (max_strain <= peak_strain) return 1.0;
    return envelope_force(max_strain) / (stiffness * max_strain);
  }
  [[nodiscard]] constexpr double damage(double max_strain) const {
    return 1.0 - integrity(max_strain);
  }
  [[nodiscard]] constexpr bool broken(double max_strain) const {
    return max_strain >= ultimate_strain;
  }

  // Energy stored in the bar at strain ε on its current branch [J].
  [[nodiscard]] constexpr double stored_energy(double strain, double max_strain,
                                               double rest_length) const {
    const double k = strain <= 0.0 ? stiffness : stiffness * integrity(max_strain);
    return 0.5 * k * strain * strain * rest_length;
  }

  // Energy dissipated so far: work along the envelope up to ε_max minus what the secant
  // branch stores at ε_max [J].  A pure function of the state, so the ledger never depends on
  // call order.  Equals ½·EA·ε_p·ε_r·L0 once the bar is broken.
  [[nodiscard]] constexpr double dissipated_energy(double max_strain, double rest_length) const {
    if (max_strain <= peak_strain) return 0.0;
    const double e = std::min(max_strain, ultimate_strain);
    const double f_peak = stiffness * peak_strain;
    const double f = envelope_force(e);
    const double ek = kink_strain();
    // Envelope work: elastic triangle + softening trapezoid(s), split at the kink.
    double work;
    if (e <= ek) {
      work = 0.5 * f_peak * peak_strain + 0.5 * (f_peak + f) * (e - peak_strain);
    } else {
      const double f_kink = kink_force_ratio * f_peak;
      work = 0.5 * f_peak * peak_strain + 0.5 * (f_peak + f_kink) * (ek - peak_strain) +
             0.5 * (f_kink + f) * (e - ek);
    }
    return (work - 0.5 * f * e) * rest_length;
  }

  [[nodiscard]] constexpr double fracture_work(double rest_length) const {
    if (kink_position >= 1.0 && kink_force_ratio == 0.0) {
      return 0.5 * stiffness * peak_strain * ultimate_strain * rest_length;
    }
    return 0.5 * stiffness * peak_strain *
           (peak_strain + (ultimate_strain - peak_strain) * (kink_position + kink_force_ratio)) *
           rest_length;
  }
};

// The ultimate strain of a bilinear softening (kink at r, ψ) with the fracture energy of the
// linear law that ends at `linear_ultimate_strain`: equal areas give
// ε_r = ε_p + (ε_r,linear − ε_p)/(r + ψ).
[[nodiscard]] constexpr double bilinear_ultimate_strain(double peak_strain,
                                                        double linear_ultimate_strain,
                                                        double kink_position,
                                                        double kink_force_ratio) {
  return peak_strain + (linear_ultimate_strain - peak_strain) / (kink_position + kink_force_ratio);
}

}  // namespace ldem
