#pragma once
// Frictional elastic contact between two touching particles (never bonded, or bonded and
// broken): what keeps fragments from interpenetrating and makes crack faces rub.
//
// Normal (overlap δ = r_i + r_j − |x_j − x_i| > 0, repulsive only):
//   linear:  F_n = k_n δ,             E_n = ½ k_n δ²
//   Hertz:   F_n = K δ^{3/2},         E_n = (2/5) K δ^{5/2},   K = (4/3) E* √R*,
//            1/E* = (1 − ν_i²)/E_i + (1 − ν_j²)/E_j,  1/R* = 1/r_i + 1/r_j
//            (Hertz 1882; Johnson 1985, "Contact Mechanics", eq. 4.22–4.23).
// Tangential: a linear spring of stiffness k_t on the elastic part ξ of the relative tangential
// displacement, limited by Coulomb friction (Cundall & Strack 1979, Géotechnique 29:47):
//   trial  ξ* = ξ + Δu_t,  F* = −k_t ξ*
//   stick  |F*| ≤ μ F_n:  F_t = F*,  ξ ← ξ*
//   slip   |F*| > μ F_n:  F_t = μ F_n F*/|F*|,  ξ ← −F_t/k_t,  slip s = |ξ*| − |ξ_new|,
//          dissipated  μ F_n·s + ½ k_t (max(|ξ_old| − μ F_n/k_t, 0))².
// The first term is the friction force times the slip distance.  The second is nonzero only when
// the cone has shrunk below the old spring (F_n dropped): the spring then first slides back to the
// cone under a friction force falling from k_t|ξ_old| to μ F_n, releasing ½ k_t (|ξ_old|² − b²),
// b = μF_n/k_t, of which μ F_n·(|ξ_old| − b) is already in the first term.  So for a step whose
// increment is collinear with ξ the returned dissipation plus the change of the spring energy
// ½ k_t |ξ|² equals the work of F_t exactly; for a turning increment the return mapping is
// first-order accurate in the step (Simo & Hughes 1998, "Computational Inelasticity", §2.2).
//
// Sign convention: Δu_t is the tangential displacement of particle j relative to i at the
// contact point; F_t acts on j (−F_t on i), like F_n n on j with n = (x_j − x_i)/|x_j − x_i|.
// When the contact plane turns, rotate_spring keeps ξ in the new tangent plane with its length
// (Luding 2008, Granular Matter 10:235, §2.2.2).
// State per contact: ξ (3 doubles).  Pure functions, no allocation.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace ldem {

struct TangentialResponse {
  std::array<double, 3> force{};   // F_t on particle j [N]
  std::array<double, 3> spring{};  // new elastic tangential displacement ξ [m]
  double energy = 0.0;             // ½ k_t |ξ|² [J]
  double dissipated = 0.0;         // friction work in this call [J] (see the header)
  double slip = 0.0;               // slip distance in this call [m]
  bool sliding = false;
};

struct ContactLaw {
  enum class Normal : std::uint8_t { linear, hertz };
  Normal normal_model = Normal::linear;
  double normal_stiffness = 0.0;      // linear: k_n [N/m]; Hertz: K [N/m^{3/2}]
  double tangential_stiffness = 0.0;  // k_t [N/m]
  double friction_coefficient = 0.0;  // μ

  [[nodiscard]] double normal_force(double overlap) const {
    if (overlap <= 0.0) return 0.0;
    return normal_model == Normal::linear ? normal_stiffness * overlap
                                          : normal_stiffness * overlap * std::sqrt(overlap);
  }
  [[nodiscard]] double normal_energy(double overlap) const {
    if (overlap <= 0.0) return 0.0;
    return normal_model == Normal::linear
               ? 0.5 * normal_stiffness * overlap * overlap
               : 0.4 * normal_stiffness * overlap * overlap * std::sqrt(overlap);
  }

  // Return mapping of the tangential spring for one increment, at normal force F_n ≥ 0.
  [[nodiscard]] TangentialResponse tangential(const std::array<double, 3>& spring,
                                              const std::array<double, 3>& increment,
                                              double normal_force_now) const {
    TangentialResponse r;
    const std::array<double, 3> trial = {spring[0] + increment[0], spring[1] + increment[1],
                                         spring[2] + increment[2]};
    const double trial_length =
        std::sqrt(trial[0] * trial[0] + trial[1] * trial[1] + trial[2] * trial[2]);
    const double limit = friction_coefficient * std::max(normal_force_now, 0.0);
    if (tangential_stiffness * trial_length <= limit) {
      r.spring = trial;
    } else {
      // Slide: the spring is pulled back along −ξ* to the friction cone.
      const double kept = limit / tangential_stiffness;
      const double f = kept / trial_length;
      r.spring = {f * trial[0], f * trial[1], f * trial[2]};
      r.slip = trial_length - kept;
      const double old_length =
          std::sqrt(spring[0] * spring[0] + spring[1] * spring[1] + spring[2] * spring[2]);
      const double released = std::max(old_length - kept, 0.0);
      r.dissipated = limit * r.slip + 0.5 * tangential_stiffness * released * released;
      r.sliding = true;
    }
    for (int k = 0; k < 3; ++k) r.force[k] = -tangential_stiffness * r.spring[k];
    r.energy = 0.5 * tangential_stiffness *
               (r.spring[0] * r.spring[0] + r.spring[1] * r.spring[1] + r.spring[2] * r.spring[2]);
    return r;
  }
};

// Hertz contact of two elastic spheres (see the header comment) with a tangential spring k_t.
inline ContactLaw hertz_contact(double young_i, double poisson_i, double radius_i, double young_j,
                                double poisson_j, double radius_j, double tangential_stiffness,
                                double friction_coefficient) {
  const double e_star =
      1.0 / ((1.0 - poisson_i * poisson_i) / young_i + (1.0 - poisson_j * poisson_j) / young_j);
  const double r_star = radius_i * radius_j / (radius_i + radius_j);
  ContactLaw c;
  c.normal_model = ContactLaw::Normal::hertz;
  c.normal_stiffness = 4.0 / 3.0 * e_star * std::sqrt(r_star);
  c.tangential_stiffness = tangential_stiffness;
  c.friction_coefficient = friction_coefficient;
  return c;
}

// ξ turned into the tangent plane of the new normal n (unit), keeping its length.
inline std::array<double, 3> rotate_spring(const std::array<double, 3>& spring,
                                           const std::array<double, 3>& normal) {
  const double along = spring[0] * normal[0] + spring[1] * normal[1] + spring[2] * normal[2];
  std::array<double, 3> t = {spring[0] - along * normal[0], spring[1] - along * normal[1],
                             spring[2] - along * normal[2]};
  const double before =
      std::sqrt(spring[0] * spring[0] + spring[1] * spring[1] + spring[2] * spring[2]);
  const double after = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  if (after == 0.0) return {0.0, 0.0, 0.0};
  const double f = before / after;
  return {f * t[0], f * t[1], f * t[2]};
}

}  // namespace ldem
