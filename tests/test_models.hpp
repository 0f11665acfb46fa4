#pragma once
// The tests' model builders: the sample lattice blocks (lattice/sample_blocks.hpp), which the
// benchmarks use too.
#include <cmath>
#include <vector>

#include "../lattice/sample_blocks.hpp"
#include "../solver/boundary.hpp"

namespace ldem::test {
using samples::box;
using samples::pmma;

// The weak-plane bar of the fracture-energy tests, along x over 6 modules of side lc: the PMMA of
// Kosteski et al. with ε_p from Rocha's flaw-size rule, ε_p = R_f·√(G_f/((1 − ν²)E)), R_f chosen so
// that ε_p = 0.025 at the bulk G_f = gf (ν = 0.25, E = 3.24 GPa, as pmma()); G_f tabulated in x:
// gf, a crack plane of weak_gf between 3.0 and 3.5·lc, and 2.5·gf from 4.5·lc on, so that the
// end gripped at x_max does not break first.
inline MaterialSpec weak_plane_pmma(double lc, double gf, double weak_gf) {
  constexpr double young = 3.24e9;
  MaterialSpec mat = pmma();
  mat.peak_strain = FieldSpec::constant_value(0.0);
  mat.failure_factor = FieldSpec::constant_value(0.025 / std::sqrt(gf / ((1 - 0.0625) * young)));
  mat.fracture_energy.kind = FieldSpec::Kind::tabulated;
  mat.fracture_energy.axis = 0;
  mat.fracture_energy.positions = {0.0,      2.9 * lc, 3.0 * lc, 3.5 * lc,
                                   3.6 * lc, 4.4 * lc, 4.5 * lc, 6 * lc};
  mat.fracture_energy.values = {gf, gf, weak_gf, weak_gf, gf, gf, 2.5 * gf, 2.5 * gf};
  return mat;
}

// The constraints of a model's declared symmetry planes as prescribed motions (the normal
// component held at zero), as the driver makes them from a case's symmetry keys; `kind` is
// velocity for the explicit solver, displacement for the quasi-static one.
inline std::vector<PrescribedMotion> mirror_motions(
    const LatticeModel& model, PrescribedMotion::Kind kind = PrescribedMotion::Kind::velocity) {
  std::vector<PrescribedMotion> out;
  for (const auto& c : model.symmetry_constraints) {
    PrescribedMotion pm;
    pm.name = "mirror";
    pm.nodes = c.nodes;
    pm.component = c.component;
    pm.kind = kind;
    out.push_back(pm);
  }
  return out;
}
}  // namespace ldem::test
