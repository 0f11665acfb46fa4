#pragma once
// The bonded-particle law: an elastic beam between two particle centres whose normal part
// softens with Rocha's bilinear law (rocha_bilinear.hpp — one law, two callers: lattice bars and
// particle bonds), with an optional Mohr–Coulomb shear limit.
//
// Geometry (Potyondy & Cundall 2004, "A bonded-particle model for rock", IJRMMS 41:1329, §2.2):
//   bond radius R_b = λ·min(r_i, r_j), length L = rest distance of the centres (≈ r_i + r_j).
//   3D, circular section:      A = π R_b²,   I = π R_b⁴/4,    J = π R_b⁴/2
//   2D, rectangle 2R_b × t:    A = 2 R_b t,  I = (2/3) R_b³ t, J unused (no twist in the plane)
//     (P&C 2004 use t = 1 for their 2D model).
// Stiffnesses (Euler–Bernoulli beam clamped in both particles, Przemieniecki 1968, "Theory of
// Matrix Structural Analysis", §5; the cohesive beam of GranOO, André, Iordanoff, Charles &
// Néauport 2012, CMAME 213–216:113, which the GranOO refractory study in the ACerS Bulletin runs;
// docs/theory.md §7):
//   k_n = E A / L     normal        [N/m]      F_n = k_n u_n  (through RochaBilinear, EA = E A)
//   k_s = 12 E I / L³ shear         [N/m]      F_s = k_s u_s
//   k_b = E I / L     bending       [N·m/rad]  M_b = k_b θ_b
//   k_t = G J / L     twisting      [N·m/rad]  M_t = k_t θ_t,   G = E / (2(1 + ν))
// These are the Euler–Bernoulli values (no shear deformation of the beam).  Timoshenko would
// divide k_s by 1 + Φ, Φ = 12 E I/(κ G A L²), which for R_b ≤ L/2 is at most ≈ 0.4: not used.
// P&C's own parallel bond takes k_s = k̄_s A with an independent k̄_s; the beam value removes that
// free parameter (the ratio k_n/k_s = L²/(12 I/A) then follows from λ).
//
// Bond-frame deformation (a total, corotational formulation: no increments, so energy and force
// are functions of the current configuration and a rigid motion of the pair changes nothing):
//   n = (x_j − x_i)/ℓ the current bond axis; a_i = Q_i n0 and a_j = Q_j n0 where the bond's
//   reference direction n0 is carried by each particle's rotation Q (relative to its reference
//   orientation); θ_i = n × a_i, θ_j = n × a_j are the end rotations relative to the chord.
//   u_n = ℓ − L,  u_s = L (θ_i + θ_j)/2,  θ_b = θ_j − θ_i,  θ_t = n·(p_i × p_j) with p = Q p0 a
//   reference vector normal to n0 carried by each particle.
// With these, the beam's energy (2EI/L)(θ_i² + θ_i·θ_j + θ_j²) splits exactly into
// ½ k_s |u_s|² + ½ k_b |θ_b|² — the four modes are uncoupled:
//   E = E_n(u_n) + d·(½ k_s |u_s|² + ½ k_b |θ_b|² + ½ k_t θ_t²),
// E_n the RochaBilinear energy of the normal strain u_n/L and d = 1 − D its secant integrity.
// The shear, bending and twisting stiffnesses soften with the same scalar d (a bond whose
// section is cracked in tension also carries less shear); the energy those modes release when
// d drops is counted in BondState::mode_dissipation.  A bond pulled to failure therefore
// dissipates exactly the Rocha fracture work ½·EA·ε_p·ε_r·L = G_f·A (ε_r from that equality).
//
// Failure:
//   - normal: ε_max ≥ ε_r (RochaBilinear::broken);
//   - optional Mohr–Coulomb shear limit [Liu et al. 2023, Sci. Rep. 13:13264, §2; P&C 2004 eq. 5]:
//     τ = |F_s|/A + |M_t| R_b/J (largest shear stress on the section), σ_c = −F_n/A (compression
//     positive), the bond breaks when τ > c + σ_c tan φ; off when cohesion = +∞ (the default).
//     A shear break is brittle: the energy stored at that instant is dissipated.
// A broken bond carries nothing, not even compression: the contact law (contact_law.hpp) takes
// over between the two particles.  (RochaBilinear keeps compression after a tensile failure;
// the lattice needs that, the particles have the contact instead.)
//
// Units: SI.  State per bond: BondState (max normal strain, released energy of the other modes,
// sheared flag) — plain data for a structure-of-arrays store beside the bond arrays.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "rocha_bilinear.hpp"

namespace ldem {

namespace parallel_bond_detail {
using V3 = std::array<double, 3>;
inline V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot(const V3& a, const V3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline V3 scale(double s, const V3& a) {
  return {s * a[0], s * a[1], s * a[2]};
}
inline V3 add(const V3& a, const V3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline V3 sub(const V3& a, const V3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
// Row-major 3×3 matrix times vector.
inline V3 apply(const std::array<double, 9>& m, const V3& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
// The same product for a matrix stored at m[0..8] (the bond loop's per-particle frame block).
inline V3 apply(const double* m, const V3& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
// (I − n nᵀ) v
inline V3 transverse(const V3& n, const V3& v) {
  return sub(v, scale(dot(n, v), n));
}

// The same operations on std::array<T, 3> for T = a lane vector (several bonds at once, one per
// lane; see LaneMath below).  Each lane does exactly what the double version does, in the same
// order: the lanes' results are the scalar results bit for bit (IEEE +, −, ×, ÷, √ are correctly
// rounded in either form, and the build contracts no multiply-add).  For T = double the
// non-template overloads above are the better match and are the ones called.
template <class T>
using V3T = std::array<T, 3>;
template <class T>
inline V3T<T> cross(const V3T<T>& a, const V3T<T>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
template <class T>
inline T dot(const V3T<T>& a, const V3T<T>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <class S, class T>
inline V3T<T> scale(const S& s, const V3T<T>& a) {
  return {s * a[0], s * a[1], s * a[2]};
}
template <class T>
inline V3T<T> add(const V3T<T>& a, const V3T<T>& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
template <class T>
inline V3T<T> sub(const V3T<T>& a, const V3T<T>& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
template <class T>
inline V3T<T> apply(const T* m, const V3T<T>& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
template <class T>
inline V3T<T> transverse(const V3T<T>& n, const V3T<T>& v) {
  return sub(v, scale(dot(n, v), n));
}
}  // namespace parallel_bond_detail

// |x|, √x and the 0/1 axis choice of normal_to, per element type T of the templates below: double
// here; the bond loop specialises LaneMath (√ only: normal_to is not used on lanes) for its lane
// vectors (several bonds at once, one per lane: particles/bonded_particle_forces.cpp) with the same
// bits per lane.
template <class T>
struct LaneMath;
template <>
struct LaneMath<double> {
  static double abs(double x) { return std::abs(x); }
  static double sqrt(double x) { return std::sqrt(x); }
  // e = the axis of the smallest of |n_x|, |n_y|, |n_z| (the first of equals) as 0/1 components.
  static std::array<double, 3> smallest_axis(double ax, double ay, double az) {
    const bool along_x = (ax <= ay) & (ax <= az);
    const bool along_y = !along_x & (ay <= az);
    const bool along_z = !along_x & !along_y;
    return {static_cast<double>(along_x), static_cast<double>(along_y),
            static_cast<double>(along_z)};
  }
};

// Deformation of the bond (see bond_kinematics); T = double, or a lane vector for several
// bonds.  Shear and bending are world-frame vectors normal to the current axis n (u_s and θ_b
// are sums of n × a terms): the beam is isotropic about its axis, so its forces and energies
// need no transverse basis (ParallelBond::evaluate).
template <class T>
struct BondDeformationT {
  T normal_elongation{};       // u_n = ℓ − L [m]
  std::array<T, 3> shear{};    // u_s [m], ⊥ n
  std::array<T, 3> bending{};  // θ_b [rad], ⊥ n
  T twist{};                   // θ_t [rad]
};
using BondDeformation = BondDeformationT<double>;

struct BondState {
  double max_normal_strain = 0.0;  // ε_max of the RochaBilinear normal part
  double mode_dissipation = 0.0;   // energy released by shear/bending/twist (and shear breaks) [J]
  bool sheared = false;            // broken by the Mohr–Coulomb limit
};

// How a bond broke (BondResponse::mode); `stress`: by the particles' stress criterion, outside the
// law (particles/particle_stress.hpp).
enum class BondBreak : std::uint8_t { none = 0, tension = 1, shear = 2, stress = 3 };

// Generalised forces ∂E/∂(deformation) (vectors ⊥ n like the deformation), the energies and the
// new state.
struct BondResponse {
  double normal_force = 0.0;               // F_n [N], tension positive
  std::array<double, 3> shear_force{};     // F_s [N]
  std::array<double, 3> bending_moment{};  // M_b [N·m]
  double twist_moment = 0.0;               // M_t [N·m]
  double energy_normal = 0.0, energy_shear = 0.0, energy_bending = 0.0, energy_twist = 0.0;  // [J]
  BondState state;
  bool broke = false;                // broke during this evaluation
  BondBreak mode = BondBreak::none;  // how (tension or shear), when it broke
  // What this evaluation added to state.mode_dissipation, term by term [J]: the beam modes'
  // secant release (d_before − d)·W, and at a shear break what the beam modes (shear, bending,
  // twist) and the normal part stored at that instant.
  double softening_release = 0.0, beam_break_release = 0.0, normal_break_release = 0.0;
  [[nodiscard]] double stored_energy() const {
    return energy_normal + energy_shear + energy_bending + energy_twist;
  }
};

// The beam modes' generalised forces at secant integrity d: d·k_s·u_s, d·k_b·θ_b, d·k_t·θ_t, for
// T = double (one bond, ParallelBond::respond) or a lane vector (several bonds at once: the
// particle bond loop's undamaged groups, d = 1).  Each lane does what the double version does.
template <class T>
struct BeamActionT {
  std::array<T, 3> shear_force{}, bending_moment{};
  T twist_moment{};
};
template <class T>
[[gnu::always_inline]] inline BeamActionT<T> beam_action(const T& d, const T& shear_stiffness,
                                                         const T& bending_stiffness,
                                                         const T& twist_stiffness,
                                                         const BondDeformationT<T>& q) {
  BeamActionT<T> out;
  for (int k = 0; k < 3; ++k) {
    out.shear_force[k] = d * shear_stiffness * q.shear[k];
    out.bending_moment[k] = d * bending_stiffness * q.bending[k];
  }
  out.twist_moment = d * twist_stiffness * q.twist;
  return out;
}

struct ParallelBond {
  RochaBilinear normal;            // EA = E·A [N], ε_p, ε_r
  double rest_length = 0.0;        // L [m]
  double shear_stiffness = 0.0;    // k_s [N/m]
  double bending_stiffness = 0.0;  // k_b [N·m/rad]
  double twist_stiffness = 0.0;    // k_t [N·m/rad]
  double area = 0.0;               // A [m²] (also the fracture area of the bond)
  double polar_moment = 0.0;       // J [m⁴] (0 in 2D)
  double bond_radius = 0.0;        // R_b [m]
  double cohesion = std::numeric_limits<double>::infinity();  // c [Pa]; +∞: no shear limit
  double friction_tangent = 0.0;                              // tan φ

  [[nodiscard]] bool broken(const BondState& s) const {
    return s.sheared || normal.broken(s.max_normal_strain);
  }
  // Energy dissipated so far [J]: the Rocha softening work plus what the other modes released.
  [[nodiscard]] double dissipated_energy(const BondState& s) const {
    return normal.dissipated_energy(s.max_normal_strain, rest_length) + s.mode_dissipation;
  }

  // The law: deformation + state → forces, energies, new state.  Pure.
  [[nodiscard]] BondResponse evaluate(const BondDeformation& q, const BondState& old) const {
    return respond(q.normal_elongation / rest_length, q, old);
  }
  // The same with the normal strain given (the bond loop forms it as ℓ·(1/L) − 1 from its
  // column of 1/L; the normal elongation of q is then not read).  The one implementation of the
  // law: ParallelBond::evaluate and the particle bond loop (particles/bonded_particle_forces.cpp)
  // both call it.
  [[nodiscard, gnu::always_inline]] BondResponse respond(double strain, const BondDeformation& q,
                                                         const BondState& old) const {
    BondResponse out;
    out.state = old;
    if (broken(old)) return out;  // nothing is carried; the contact law takes over
    const double integrity_before = normal.integrity(old.max_normal_strain);
    out.normal_force = normal.force(strain, out.state.max_normal_strain);
    const double d = normal.integrity(out.state.max_normal_strain);
    const double ws = 0.5 * shear_stiffness *
                      (q.shear[0] * q.shear[0] + q.shear[1] * q.shear[1] + q.shear[2] * q.shear[2]);
    const double wb =
        0.5 * bending_stiffness *
        (q.bending[0] * q.bending[0] + q.bending[1] * q.bending[1] + q.bending[2] * q.bending[2]);
    const double wt = 0.5 * twist_stiffness * q.twist * q.twist;
    // Secant damage at fixed deformation releases (d_before − d)·W (energy of a secant model).
    out.softening_release = (integrity_before - d) * (ws + wb + wt);
    out.state.mode_dissipation += out.softening_release;
    if (normal.broken(out.state.max_normal_strain)) {
      out.normal_force = 0.0;
      out.broke = true;
      out.mode = BondBreak::tension;
      return out;
    }
    out.energy_normal = normal.stored_energy(strain, out.state.max_normal_strain, rest_length);
    out.energy_shear = d * ws;
    out.energy_bending = d * wb;
    out.energy_twist = d * wt;
    const BeamActionT<double> beam =
        beam_action<double>(d, shear_stiffness, bending_stiffness, twist_stiffness, q);
    out.shear_force = beam.shear_force;
    out.bending_moment = beam.bending_moment;
    out.twist_moment = beam.twist_moment;
    if (std::isfinite(cohesion)) {
      const double shear_stress =
          std::hypot(out.shear_force[0], out.shear_force[1], out.shear_force[2]) / area +
          (polar_moment > 0.0 ? std::abs(out.twist_moment) * bond_radius / polar_moment : 0.0);
      const double compression = -out.normal_force / area;
      if (shear_stress > cohesion + compression * friction_tangent) {
        // A brittle shear break: what the bond stores at this instant is released at once.
        BondResponse broke;
        broke.state = out.state;
        broke.softening_release = out.softening_release;
        broke.beam_break_release = out.energy_shear + out.energy_bending + out.energy_twist;
        broke.normal_break_release = out.energy_normal;
        broke.state.mode_dissipation += broke.beam_break_release;
        broke.state.mode_dissipation += broke.normal_break_release;
        broke.state.sheared = true;
        broke.broke = true;
        broke.mode = BondBreak::shear;
        return broke;
      }
    }
    return out;
  }
};

// Material of the bonds of one specimen.
struct BondMaterial {
  double young_modulus = 0.0;     // E of the bond [Pa]
  double poisson_ratio = 0.25;    // ν of the bond, for G = E/(2(1+ν))
  double radius_factor = 1.0;     // λ: R_b = λ min(r_i, r_j)
  double tensile_strength = 0.0;  // σ_t [Pa]: ε_p = σ_t/E
  double fracture_energy = 0.0;   // G_f [J/m²]: ε_r from ½·EA·ε_p·ε_r·L = G_f·A
  double cohesion = std::numeric_limits<double>::infinity();  // c [Pa]
  double friction_tangent = 0.0;                              // tan φ
  double thickness = 1.0;  // t [m] of a 2D model (section 2R_b × t)
};

// The bond between particles of radii r_i, r_j at rest distance L, 3D (dimension 3) or 2D.
// Throws std::invalid_argument for inadmissible input, including ε_r ≤ ε_p (snap-back: the bond
// would release more energy at its peak than G_f·A; a longer bond or a larger G_f is needed).
inline ParallelBond make_parallel_bond(const BondMaterial& m, double r_i, double r_j,
                                       double rest_length, int dimension) {
  if (!(m.young_modulus > 0.0) || !(m.tensile_strength > 0.0) || !(m.fracture_energy > 0.0) ||
      !(m.radius_factor > 0.0) || !(rest_length > 0.0) || !(m.poisson_ratio > -1.0) ||
      !(m.poisson_ratio < 0.5) || !(m.thickness > 0.0) || !(m.cohesion > 0.0)) {
    throw std::invalid_argument(
        "parallel bond: E, tensile strength, G_f, λ, L, thickness and cohesion must be > 0 and "
        "ν in (−1, 0.5)");
  }
  ParallelBond b;
  b.rest_length = rest_length;
  b.bond_radius = m.radius_factor * std::min(r_i, r_j);
  const double rb = b.bond_radius;
  double inertia = 0.0;
  if (dimension == 3) {
    b.area = std::numbers::pi * rb * rb;
    inertia = std::numbers::pi * rb * rb * rb * rb / 4.0;
    b.polar_moment = 2.0 * inertia;
  } else {
    b.area = 2.0 * rb * m.thickness;
    inertia = 2.0 / 3.0 * rb * rb * rb * m.thickness;
    b.polar_moment = 0.0;
  }
  const double e = m.young_modulus, l = rest_length;
  const double shear_modulus = e / (2.0 * (1.0 + m.poisson_ratio));
  b.normal.stiffness = e * b.area;
  b.normal.peak_strain = m.tensile_strength / e;
  // ½·EA·ε_p·ε_r·L = G_f·A  ⇒  ε_r = 2 G_f / (E ε_p L).
  b.normal.ultimate_strain = 2.0 * m.fracture_energy / (e * b.normal.peak_strain * l);
  if (!(b.normal.ultimate_strain > b.normal.peak_strain)) {
    throw std::invalid_argument(
        "parallel bond: ultimate strain " + std::to_string(b.normal.ultimate_strain) +
        " <= peak strain " + std::to_string(b.normal.peak_strain) +
        " for L = " + std::to_string(l) + " m (snap-back); needs L < 2 G_f E / σ_t² = " +
        std::to_string(2.0 * m.fracture_energy * e / (m.tensile_strength * m.tensile_strength)) +
        " m");
  }
  b.shear_stiffness = 12.0 * e * inertia / (l * l * l);
  b.bending_stiffness = e * inertia / l;
  b.twist_stiffness = shear_modulus * b.polar_moment / l;
  b.cohesion = m.cohesion;
  b.friction_tangent = m.friction_tangent;
  return b;
}

// --- From particle positions and rotations to the bond frame, and back ----------------------

// The pair as the integrator sees it.  Rotations are row-major matrices of each particle
// relative to its reference orientation (the one it had when the bond formed).
struct BondPose {
  std::array<double, 3> separation{};           // x_j − x_i [m]
  std::array<double, 3> reference_direction{};  // n0, unit
  std::array<double, 9> rotation_i{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 9> rotation_j{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

// Everything the back-mapping needs, and the deformation (T = double, or a lane vector).
template <class T>
struct BondKinematicsT {
  BondDeformationT<T> deformation;
  T length{};                         // ℓ [m]
  std::array<T, 3> axis{};            // n
  std::array<T, 3> arm_i{}, arm_j{};  // a_i, a_j
  std::array<T, 3> ref_i{}, ref_j{};  // p_i, p_j
};
using BondKinematics = BondKinematicsT<double>;

// A unit vector normal to n, a fixed function of n (the twist reference p0): n × e with
// e the axis of n's smallest component (the first of equals).  The axis is chosen without a
// branch, as 0/1 components of e: the bond loop calls this per bond with directions in random
// order, where a branch was mispredicted about half the time (bench/esys/README.md).  n × e is
// the same products of the same values as with e picked by a branch: the same bits.
template <class T>
[[gnu::always_inline]] inline std::array<T, 3> normal_to_lanes(const std::array<T, 3>& n) {
  using namespace parallel_bond_detail;
  using M = LaneMath<T>;
  const std::array<T, 3> e = M::smallest_axis(M::abs(n[0]), M::abs(n[1]), M::abs(n[2]));
  const std::array<T, 3> p = cross(n, e);
  return scale(1.0 / M::sqrt(dot(p, p)), p);
}
inline std::array<double, 3> normal_to(const std::array<double, 3>& n) {
  return normal_to_lanes<double>(n);
}

// The kinematics with the twist reference p0 = normal_to(n0) given: p0 depends on the rest state
// only, so the bond loop stores it per bond instead of recomputing it every step.  Rotations are
// row-major 3×3 blocks at rotation_i[0..8], rotation_j[0..8].  Always inlined: called once per
// bond per step, and a call returning this struct through memory cost a third of the particle
// step (bench/esys/README.md).  The same operations in the same order as ever: bit-identical.
// bond_kinematics_lanes is the same for T = a lane vector, several bonds at once.
template <class T>
[[gnu::always_inline]] inline BondKinematicsT<T> bond_kinematics_lanes(
    const std::array<T, 3>& separation, const std::array<T, 3>& reference_direction,
    const std::array<T, 3>& twist_reference, const T* rotation_i, const T* rotation_j,
    const T& rest_length) {
  using namespace parallel_bond_detail;
  using V = std::array<T, 3>;
  // Built from its parts in one aggregate initialisation: a default-constructed k (zeroed
  // members, then assigned) cost a 900-byte memset per lane group in the bond loop.
  const T length = LaneMath<T>::sqrt(dot(separation, separation));
  const V n = scale(1.0 / length, separation);
  const V arm_i = apply(rotation_i, reference_direction);
  const V arm_j = apply(rotation_j, reference_direction);
  const V ref_i = apply(rotation_i, twist_reference);
  const V ref_j = apply(rotation_j, twist_reference);
  const V theta_i = cross(n, arm_i), theta_j = cross(n, arm_j);
  const V us = scale(0.5 * rest_length, add(theta_i, theta_j));
  const V tb = sub(theta_j, theta_i);
  const BondDeformationT<T> deformation{length - rest_length, us, tb, dot(n, cross(ref_i, ref_j))};
  return BondKinematicsT<T>{deformation, length, n, arm_i, arm_j, ref_i, ref_j};
}
[[gnu::always_inline]] inline BondKinematics bond_kinematics(
    const std::array<double, 3>& separation, const std::array<double, 3>& reference_direction,
    const std::array<double, 3>& twist_reference, const double* rotation_i,
    const double* rotation_j, double rest_length) {
  return bond_kinematics_lanes<double>(separation, reference_direction, twist_reference, rotation_i,
                                       rotation_j, rest_length);
}

inline BondKinematics bond_kinematics(const BondPose& pose, double rest_length) {
  return bond_kinematics(pose.separation, pose.reference_direction,
                         normal_to(pose.reference_direction), pose.rotation_i.data(),
                         pose.rotation_j.data(), rest_length);
}

// Forces and moments on the two particles: minus the gradient of the bond energy with respect
// to x_i, x_j and to small world-frame rotations δφ_i, δφ_j (R → (I + [δφ]×) R).  With
// g_i = ∂E/∂θ_i = (L/2) F_s − M_b and g_j = (L/2) F_s + M_b as vectors, δθ_i = δn × a_i +
// n × (δφ_i × a_i) and δn = (I − n nᵀ) δ(x_j − x_i)/ℓ give
//   ∂E/∂(x_j − x_i) = F_n n + [(a_i × g_i) + (a_j × g_j) + M_t (p_i × p_j)]_⊥ / ℓ,
//   ∂E/∂φ_i = a_i × (g_i × n) + M_t p_i × (p_j × n),  ∂E/∂φ_j = a_j × (g_j × n) + M_t p_j × (n ×
//   p_i).
template <class T>
struct BondLoadsT {
  std::array<T, 3> force_i{}, force_j{}, moment_i{}, moment_j{};  // [N], [N·m]
};
using BondLoads = BondLoadsT<double>;
// The generalised forces of BondResponse for T = double or a lane vector.
template <class T>
struct BondActionT {
  T normal_force{};
  std::array<T, 3> shear_force{}, bending_moment{};
  T twist_moment{};
};
template <class T>
[[gnu::always_inline]] inline BondLoadsT<T> bond_loads_lanes(const BondKinematicsT<T>& k,
                                                             const BondActionT<T>& r,
                                                             const T& rest_length) {
  using namespace parallel_bond_detail;
  using V = std::array<T, 3>;
  const V& n = k.axis;
  const V& fs = r.shear_force;
  const V& mb = r.bending_moment;
  const V gi = sub(scale(0.5 * rest_length, fs), mb);
  const V gj = add(scale(0.5 * rest_length, fs), mb);
  const T mt = r.twist_moment;
  const V rotational =
      add(add(cross(k.arm_i, gi), cross(k.arm_j, gj)), scale(mt, cross(k.ref_i, k.ref_j)));
  const V de_dr = add(scale(r.normal_force, n), scale(1.0 / k.length, transverse(n, rotational)));
  BondLoadsT<T> out;
  out.force_j = scale(-1.0, de_dr);
  out.force_i = de_dr;
  out.moment_i =
      scale(-1.0, add(cross(k.arm_i, cross(gi, n)), scale(mt, cross(k.ref_i, cross(k.ref_j, n)))));
  out.moment_j =
      scale(-1.0, add(cross(k.arm_j, cross(gj, n)), scale(mt, cross(k.ref_j, cross(n, k.ref_i)))));
  return out;
}
[[gnu::always_inline]] inline BondLoads bond_loads(const BondKinematics& k, const BondResponse& r,
                                                   double rest_length) {
  return bond_loads_lanes<double>(
      k, {r.normal_force, r.shear_force, r.bending_moment, r.twist_moment}, rest_length);
}

}  // namespace ldem
