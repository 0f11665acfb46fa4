#pragma once
// Small lattice blocks for the tests and the benchmarks: a PMMA-like material (Table 1 of
// Kosteski et al., docs/theory.md §2) and a box of cubic modules.
#include "../constitutive/material_field.hpp"
#include "cubic_lattice.hpp"

namespace ldem::samples {

inline MaterialSpec pmma(double poisson = 0.25) {
  MaterialSpec m;
  m.young_modulus = FieldSpec::constant_value(3.24e9);
  m.poisson_ratio = poisson;
  m.density = FieldSpec::constant_value(1190.0);
  m.fracture_energy = FieldSpec::constant_value(352.3);
  m.peak_strain = FieldSpec::constant_value(0.025);
  return m;
}

inline LatticeSpec box(int nx, int ny, int nz, double spacing = 5e-5) {
  LatticeSpec l;
  l.spacing = spacing;
  l.modules = {nx, ny, nz};
  return l;
}

}  // namespace ldem::samples
