#pragma once
// From material properties at a bar's midpoint to the parameters of its bilinear law
// [docs/theory.md §2; BNRT PREPVAR.f90].
//
//   ε_p = R_f·√(G_f / ((1 − ν²)·E))      (R_f in m^-1/2, the "failure factor"; R_f = 1/√d_eq)
//   energy equality  ½·EA·ε_p·ε_r·L = G_f·A_f   ⇒   k_r = ε_r/ε_p = 2·G_f·A_f / (EA·ε_p²·L)
//
// k_r < 1 means the bar would snap back (dissipate less than its elastic energy at the peak): the
// model is refused.  For a bar of length L = β·Lc, EA = a·E·Lc², A_f = c·Lc², k_r scales as 1/Lc,
// so the largest Lc with k_r ≥ 1 is Lc·k_r (the lattice's snap-back error names it).
#include <cmath>
#include <vector>

#include "bar_law.hpp"
#include "nayfeh_hefzy.hpp"
#include "rocha_bilinear.hpp"

namespace ldem {

// What a bar's law needs from the material at its midpoint.  Exactly one of the ways to fix
// the softening must be set: either ultimate_strain (ε_r given) or ultimate_ratio (k_r given), or
// neither, in which case k_r follows from the energy equality with fracture_energy.
struct BarMaterial {
  double young_modulus = 0.0;    // E [Pa]
  double poisson_ratio = 0.25;   // ν of the lattice (enters ε_p through 1 − ν²)
  double fracture_energy = 0.0;  // G_f [J/m²]
  double peak_strain = 0.0;      // ε_p; if 0, from failure_factor
  double failure_factor = 0.0;   // R_f [m^-1/2]
  double ultimate_strain = 0.0;  // ε_r if > 0
  double ultimate_ratio = 0.0;   // k_r if > 0
};

struct BarGeometry {
  double rigidity = 0.0;       // EA [N]
  double rest_length = 0.0;    // L0 [m]
  double fracture_area = 0.0;  // A_f [m²]
};

inline double peak_strain_from_failure_factor(const BarMaterial& m) {
  return m.failure_factor *
         std::sqrt(m.fracture_energy /
                   ((1.0 - m.poisson_ratio * m.poisson_ratio) * m.young_modulus));
}

// The law of one bar.  Does not check k_r ≥ 1: the caller reports all offending bars at once.
inline RochaBilinear calibrate_bar(const BarMaterial& m, const BarGeometry& g) {
  RochaBilinear law;
  law.stiffness = g.rigidity;
  law.peak_strain = m.peak_strain > 0.0 ? m.peak_strain : peak_strain_from_failure_factor(m);
  if (m.ultimate_strain > 0.0) {
    law.ultimate_strain = m.ultimate_strain;
  } else if (m.ultimate_ratio > 0.0) {
    law.ultimate_strain = m.ultimate_ratio * law.peak_strain;
  } else {
    const double kr = 2.0 * m.fracture_energy * g.fracture_area /
                      (g.rigidity * law.peak_strain * law.peak_strain * g.rest_length);
    law.ultimate_strain = kr * law.peak_strain;
  }
  return law;
}

inline double ultimate_ratio(const RochaBilinear& law) {
  return law.ultimate_strain / law.peak_strain;
}

// The per-bar columns of a calibrated linear-softening bar (what every law's `calibrate` starts
// from, bar_law.hpp).
inline BarParams bar_params(const RochaBilinear& law) {
  return {law.stiffness, law.peak_strain, law.ultimate_strain};
}

// Linear-softening bars every law's conformance samples start from: the longitudinal and the
// diagonal bar of a module of the PMMA of Kosteski et al. (their Table 1; docs/theory.md §2),
// calibrated as the lattice front end does; the snap-back limit BNRT accepts (k_r = 1.01); and a
// long softening tail (k_r = 50, a coarse concrete-like bar: EA = 1e6 N, ε_p = 1e-4).
inline std::vector<BarParams> linear_sample_bars() {
  const double young = 3.24e9, poisson = 0.25, fracture_energy = 352.3, spacing = 5e-5;
  const auto module = NayfehHefzy::from_poisson(poisson);
  BarMaterial pmma;
  pmma.young_modulus = young;
  pmma.poisson_ratio = poisson;
  pmma.fracture_energy = fracture_energy;
  pmma.peak_strain = 0.025;
  const double rigidity_l = module.longitudinal_factor() * young * spacing * spacing;
  const double rigidity_d = module.diagonal_factor() * young * spacing * spacing;
  const double area_l = fracture_area_coefficient() * spacing * spacing;
  const BarGeometry longitudinal{rigidity_l, spacing, area_l};
  const BarGeometry diagonal{rigidity_d, std::sqrt(3.0) / 2.0 * spacing,
                             rigidity_d / rigidity_l * area_l};
  return {bar_params(calibrate_bar(pmma, longitudinal)), bar_params(calibrate_bar(pmma, diagonal)),
          BarParams{1.0, 1e-4, 1.01e-4}, BarParams{1.0e6, 1e-4, 5e-3}};
}

}  // namespace ldem
