#pragma once
// Strength of the diagonals at a free surface, so that a crack plane reaching a free face or edge
// dissipates G_f per unit area as it does in the interior [docs/theory.md §2, "Crack planes at a
// free surface"].
//
// A corner node on a free face has its diagonals on the inner side only (2 per side of a crack
// plane, 1 on an edge line).  Once the edge and centre bars of a crack plane next to it have
// softened, their inward pull lets the node slide inwards and rotate both sets of diagonals about
// it at nearly constant length: the diagonals on the far side of the crack no longer hold it, and
// its single x-edge bar (weight ½, or ¼ on an edge line) is all that keeps it on its side.  That
// bar then breaks and the node goes with the other side (with a half-toughness plane: +20 % at one
// free edge, +37 % for a free bar 4 × 4 modules across).  An interior node cannot slide (its
// diagonals pull in opposite directions) and a node on a mirror plane or a plane-strain face is
// held normal to it.
//
// The node stays if its crack-plane diagonals cannot pull harder along the crack normal than its
// edge bar can hold: n_d diagonals of rigidity EA_d at direction cosine 1/√3 against an edge bar of
// weight w = n_d/4 (w = ½ with two diagonals, ¼ with one):
//
//     n_d·EA_d·s·ε_p/√3 ≤ (n_d/4)·EA_l·ε_p   ⇔   s ≤ √3·EA_l/(4·EA_d) = 3/(8δ)
//
// (EA_d/EA_l = 2δ/√3)
//
// so the free-surface diagonals get ε_p·s with s = min(1, 3/(8δ)) (1/3 at ν = 0.25) and ε_r/s,
// which keeps each bar's fracture work ½·EA·ε_p·ε_r·L = G_f·A_f, its rigidity and so every elastic
// constant; k_r rises by 1/s², so no new bar can snap back.  Left out: the two faces of a body one
// module layer thick along a single axis (a plate: the whole body would be their surface layer)
// and, in cubic_lattice.cpp, every face when the bars crush (ε_pc = −c·ε_p would follow the weaker
// ε_p).  A body one module across along two axes (a bar 1 × 1 modules across) has no interior
// either: every node lies on an edge line (n_d = 1, w = ¼), where the same bound holds, and no
// other bar can hold it (its x-edge bar would need 1/s = 8δ/3 times its strength, past
// snap-back), so its faces are calibrated.
#include <array>

#include "../constitutive/nayfeh_hefzy.hpp"
#include "../constitutive/rocha_bilinear.hpp"
#include "lattice_spec.hpp"

namespace ldem {

// s = min(1, 3/(8δ)): the peak-strain factor of a diagonal whose corner node lies on a free
// surface.
inline double free_surface_diagonal_strength_factor(const NayfehHefzy& nh) {
  const double s = 3.0 / (8.0 * nh.delta);
  return s < 1.0 ? s : 1.0;
}

// ε_p·s and ε_r/s: the same fracture work (and rigidity), a lower strength.
inline void scale_strength_keeping_fracture_work(RochaBilinear& law, double s) {
  law.peak_strain *= s;
  law.ultimate_strain /= s;
}

// True when the corner node (i, j, k) of a box of modules lies on a free surface: one of the 8
// module slots around it is empty and is not the image of a kept module across a mirror plane, a
// plane-strain face or a face held along its normal (a cut-out's wall counts as free).  kept(i, j,
// k) is false outside the box.
template <class Kept>
bool corner_on_free_surface(int i, int j, int k, const LatticeSpec& spec, const Kept& kept) {
  const std::array<int, 3> n = spec.modules;
  // Axis d is a single free module layer: one module across with both faces free (a mirror, a
  // plane-strain face or a held face on either side makes the body it stands for thicker).
  std::array<bool, 3> single_layer{};
  int single_layers = 0;
  for (int d = 0; d < 3; ++d) {
    single_layer[d] = n[d] == 1 && !(spec.plane_strain && d == 2);
    for (const SymmetrySpec& s : spec.symmetry) single_layer[d] = single_layer[d] && s.axis != d;
    for (const SymmetrySpec& s : spec.held_faces) single_layer[d] = single_layer[d] && s.axis != d;
    single_layers += single_layer[d];
  }
  for (int a = -1; a <= 0; ++a)
    for (int b = -1; b <= 0; ++b)
      for (int c = -1; c <= 0; ++c) {
        std::array<int, 3> m = {i + a, j + b, k + c};
        for (int d = 0; d < 3; ++d) {
          const int side = m[d] < 0 ? 0 : (m[d] >= n[d] ? 1 : -1);
          if (side < 0) continue;
          // A plane-strain face (out-of-plane displacement fixed) and a face moved along its
          // normal hold their nodes like a mirror.  Across a single module layer every node of the
          // body lies on the two faces: weakening their diagonals would weaken the whole body, not
          // a surface layer, so those faces are left as they are (the trade-off, measured, is in
          // docs/theory.md §2) — unless a second axis is a single layer too: then every node is on
          // an edge line of the two, and only their diagonals' strength can hold it.
          bool mirrored = (spec.plane_strain && d == 2) || (single_layer[d] && single_layers == 1);
          for (const SymmetrySpec& s : spec.symmetry) mirrored |= s.axis == d && s.side == side;
          for (const SymmetrySpec& s : spec.held_faces) mirrored |= s.axis == d && s.side == side;
          // Reflect the slot into the box across a mirror; leave it outside (empty) otherwise.
          if (mirrored) m[d] = side == 0 ? 0 : n[d] - 1;
        }
        if (!kept(m[0], m[1], m[2])) return true;
      }
  return false;
}

}  // namespace ldem
