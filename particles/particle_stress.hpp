#pragma once
// The equivalent Cauchy (virial) stress of each particle, and the stress-based failure criterion
// of the GranOO refractory study (ACerS Bulletin, "Discrete element modeling — a promising method
// for refractory microstructure design"; docs/theory.md §7) that uses it.
//
// Virial stress of particle i (the discrete form GranOO uses for its non-local failure model,
// André, Jebahi, Iordanoff, Charles & Néauport 2013, CMAME 265:136, eq. 5, which that study calls
// "the virial stress converted into the equivalent Cauchy stress tensor of each discrete
// element"; Potyondy & Cundall 2004 §2.3 give the same sum for a measurement region):
//
//   σ_i = (1/V_i) Σ_c sym(r_ic ⊗ f_ic),   V_i = v_i / φ
//
// with, over every interaction c of particle i, f_ic the force the neighbour (or wall) exerts on
// i and r_ic the vector from i's centre to the point where it acts:
//   bond (intact):   the midpoint of the centres, r_ic = ±(x_j − x_i)/2 (André et al. 2013 take
//                    half the branch vector);
//   contact:         the middle of the overlap, r_ic = (r_i − δ/2) n, the lever arm the solver
//                    uses for the contact's moment (bonded_particle_forces.cpp);
//   wall:            the foot of the centre on the wall, r_ic = −s n_wall;
// v_i the particle's volume ((4/3)π r³, or π r² t for a disc of thickness t) and φ the packing's
// solid fraction, so that Σ_i V_i is the specimen's volume.  Tension is positive.  The
// symmetric part is kept (the bond shear force makes r ⊗ f slightly non-symmetric; the
// skew part is balanced by the bond moments, not a stress).
//
// Why the sum is the macroscopic stress: for a body at rest Σ_i x_i ⊗ (f_int,i + f_ext,i) = 0, and
// Σ_i x_i ⊗ f_int,i = −Σ_bonds (x_j − x_i) ⊗ f_ij, so Σ_i V_i σ_i = Σ_i x_i ⊗ f_ext,i (the Love–
// Weber identity; Christoffersen, Mehrabadi & Nemat-Nasser 1981, J. Appl. Mech. 48:339): the
// volume average of the particle stresses is the external load's first moment over the volume.
//
// Failure (the GranOO study, "Failure criteria and manual calibration": an asymmetric Rankine
// criterion on the principal stresses σ1 ≥ σ2 ≥ σ3 of each element): particle i fails when
//   σ1 > σ_t   or   σ3 < −σ_c,
// and then every intact bond of i breaks (the bonds in that study are elastic cohesive beams; the
// criterion replaces the bond-level law).  The study calibrated σ_t = 13.5 MPa, σ_c = 200 MPa.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace ldem {

struct StressCriterion {
  bool enabled = false;           // false: the bonds' own law (Rocha/Hillerborg, Mohr–Coulomb)
  double tensile_strength = 0.0;  // σ_t [Pa]
  double compressive_strength = 0.0;  // σ_c [Pa], positive
};

// Components of a symmetric stress in the order xx, yy, zz, yz, zx, xy (Voigt).
constexpr int kStressComponents = 6;

// s += sym(r ⊗ f).
inline void add_virial(double* s, const std::array<double, 3>& r, const std::array<double, 3>& f) {
  s[0] += r[0] * f[0];
  s[1] += r[1] * f[1];
  s[2] += r[2] * f[2];
  s[3] += 0.5 * (r[1] * f[2] + r[2] * f[1]);
  s[4] += 0.5 * (r[2] * f[0] + r[0] * f[2]);
  s[5] += 0.5 * (r[0] * f[1] + r[1] * f[0]);
}

// Eigenvalues of the symmetric tensor s (Voigt order), largest first: the closed form of the
// characteristic cubic with the trigonometric substitution (Smith 1961, "Eigenvalues of a
// symmetric 3 × 3 matrix", Comm. ACM 4:168).  Accurate to a few ulp of the largest component for
// well-separated roots, which is all a strength check needs.
inline std::array<double, 3> principal_stresses(const double* s) {
  const double xx = s[0], yy = s[1], zz = s[2], yz = s[3], zx = s[4], xy = s[5];
  const double off = yz * yz + zx * zx + xy * xy;
  const double mean = (xx + yy + zz) / 3.0;
  const double dx = xx - mean, dy = yy - mean, dz = zz - mean;
  const double p2 = dx * dx + dy * dy + dz * dz + 2.0 * off;
  if (!(p2 > 0.0)) return {mean, mean, mean};
  const double p = std::sqrt(p2 / 6.0);
  // det((s − mean I)/p) / 2 = cos(3θ)
  const double bx = dx / p, by = dy / p, bz = dz / p, byz = yz / p, bzx = zx / p, bxy = xy / p;
  const double det =
      bx * (by * bz - byz * byz) - bxy * (bxy * bz - byz * bzx) + bzx * (bxy * byz - by * bzx);
  const double c = std::clamp(0.5 * det, -1.0, 1.0);
  const double phi = std::acos(c) / 3.0;
  const double s1 = mean + 2.0 * p * std::cos(phi);
  const double s3 = mean + 2.0 * p * std::cos(phi + 2.0 * std::numbers::pi / 3.0);
  const double s2 = 3.0 * mean - s1 - s3;
  return {s1, s2, s3};
}

// Does a particle with stress s fail under the criterion?
inline bool stress_criterion_fails(const StressCriterion& c, const double* s) {
  const std::array<double, 3> p = principal_stresses(s);
  return p[0] > c.tensile_strength || p[2] < -c.compressive_strength;
}

}  // namespace ldem
