#pragma once
#include <cmath>
// What the cubic-lattice front end is asked to build: a box of modules, minus cut-outs, with
// notches, symmetry planes and named node sets.  Plain data, filled by io/case_file.cpp.
#include <array>
#include <string>
#include <vector>

#include "../constitutive/material_field.hpp"

namespace ldem {

struct CutoutSpec {
  enum class Shape { box, cylinder, polygon };
  Shape shape = Shape::box;
  std::string name;                    // for the rim node set "<name>_rim"
  std::array<double, 3> min{}, max{};  // box
  std::array<double, 2> center{};      // cylinder axis along z through (x, y)
  double radius = 0.0;
  std::vector<std::array<double, 2>> vertices;  // polygon in x–y, extruded along z
  // A module is removed when its centre lies inside the shape.
};

// A notch: the bars that cross it start broken.  A segment in the x–y plane extruded over
// [z_min, z_max] (default: the whole thickness).  A bar is cut when its two end nodes lie strictly
// on opposite sides of the notch line and the crossing lies within the segment.
struct NotchSpec {
  std::array<double, 2> from{}, to{};
  double z_min = -1e300, z_max = 1e300;
};

// Mirror-symmetry plane normal to `axis` through the lattice face at `side` (0 = min, 1 = max):
// the normal displacement of the nodes on that face is fixed.  The boundary weighting of bars and
// masses is exactly what such a plane needs [docs/theory.md §1].
struct SymmetrySpec {
  int axis = 0;
  int side = 0;
};

struct MaterialSpec {
  std::string law = "rocha_bilinear";
  FieldSpec young_modulus;      // E [Pa]
  double poisson_ratio = 0.25;  // ν of the lattice, in (0, 0.5)
  FieldSpec density;            // ρ [kg/m³], evaluated at nodes
  FieldSpec fracture_energy;    // G_f [J/m²]
  // Exactly one way to set ε_p: peak_strain, failure_factor R_f [m^-1/2], or flaw_size d_eq [m]
  // (R_f = 1/√d_eq).  Unset fields have kind constant and value 0.
  FieldSpec peak_strain;
  FieldSpec failure_factor;
  FieldSpec flaw_size;
  // At most one of: ultimate_strain ε_r, ultimate_ratio k_r; neither → energy equality.
  FieldSpec ultimate_strain;
  FieldSpec ultimate_ratio;
  // Softening shape of every bar (constitutive/rocha_bilinear.hpp): linear, or bilinear with the
  // kink at force ψ·F_p and at the fraction r of the softening range (defaults: Petersson 1981,
  // ψ = 1/3, r = 2/9 of the range, i.e. w_k = 0.8·G_f/f_t of w_c = 3.6·G_f/f_t), with the fracture
  // energy of the linear law kept.
  bool bilinear_softening = false;
  double kink_stress_ratio = 1.0 / 3.0;     // ψ
  double kink_strain_fraction = 2.0 / 9.0;  // r
  // Rate-dependent strength and fracture energy (off when strain_rate = 0): at the test's nominal
  // strain rate ε̇ the dynamic increase factor DIF = 1 + (ε̇/ε̇_0)^n multiplies the bars' peak
  // strain (strength) and DIF² their fracture energy, the power law of the CEB-FIP Model Code
  // 2010 §5.1.11 form fitted to rock and concrete data (e.g. Zhang & Zhao 2014, Rock Mech Rock
  // Eng 47:1411).  G_f × DIF² keeps k_r: the softening's brittleness, checked at build, does not
  // change with rate (measured G_f of rocks rises at least as fast as the strength).  This acts
  // at the specimen level, through the nominal rate, not through each bar's own strain rate.
  double strain_rate = 0.0;            // ε̇ [1/s] of the test; 0 = no rate effect
  double reference_strain_rate = 1.0;  // ε̇_0 [1/s]
  double rate_exponent = 1.0;          // n
  // Compressive failure of the bars (constitutive/rocha_bilinear.hpp; off when the ratio is 0):
  // ε_pc = −c·ε_p, and crushing a bar dissipates g times its tensile fracture work (so the
  // crushing energy per unit of the bar's fracture area is G_c = g·G_f).  Both follow ε_p and
  // G_f through fields and the rate dependence.
  double compressive_strength_ratio = 0.0;         // c = f_c/f_t of a bar
  double compressive_fracture_energy_ratio = 0.0;  // g = G_c/G_f
  // Seeded random perturbation of node positions, as a fraction of Lc (0 = none).
  double position_jitter = 0.0;
  std::uint64_t jitter_seed = 0;
};

inline double dynamic_increase_factor(const MaterialSpec& m) {
  if (!(m.strain_rate > 0.0)) return 1.0;
  return 1.0 + std::pow(m.strain_rate / m.reference_strain_rate, m.rate_exponent);
}

struct LatticeSpec {
  double spacing = 0.0;                 // Lc [m]
  std::array<int, 3> modules{1, 1, 1};  // nx, ny, nz
  std::array<double, 3> origin{};
  bool plane_strain = false;  // one module thick, out-of-plane (z) displacement fixed
  // Diagonals to free-surface corners at the strength 3/(8δ)·ε_p with the same fracture work, so
  // that a crack plane reaching a free face dissipates G_f per unit area (surface_calibration.hpp,
  // docs/theory.md §2).  Off by default: it lowers the strength of free surfaces wherever their
  // diagonals carry the load, which moves the loop's fits (docs/theory.md §2).
  bool free_surface_calibration = false;
  std::vector<CutoutSpec> cutouts;
  std::vector<NotchSpec> notches;
  std::vector<SymmetrySpec> symmetry;
  // Faces whose normal displacement a boundary condition prescribes (io/case_file.cpp fills it
  // from [[boundary]] on a face set along its normal): like a mirror plane, they hold their nodes
  // normal to the face, so their diagonals keep the bulk strength (surface_calibration.hpp).
  std::vector<SymmetrySpec> held_faces;
};

}  // namespace ldem
