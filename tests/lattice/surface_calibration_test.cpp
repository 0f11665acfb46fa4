// The free-surface calibration of the diagonals (lattice/surface_calibration.hpp): which bars, by
// how much, and that it keeps every bar's rigidity and fracture work.
#include <catch2/catch.hpp>
#include <cmath>

#include "../../constitutive/nayfeh_hefzy.hpp"
#include "../../lattice/surface_calibration.hpp"
#include "../test_models.hpp"

using namespace ldem;

namespace {

bool on_boundary(double v, double lo, double hi) {
  return std::abs(v - lo) < 1e-12 || std::abs(v - hi) < 1e-12;
}

}  // namespace

TEST_CASE("free-surface strength factor is 3/(8 delta), at most 1", "[lattice]") {
  // √3·EA_l/(4·EA_d) with EA_d/EA_l = 2δ/√3 [docs/theory.md §2].
  const NayfehHefzy nh = NayfehHefzy::from_poisson(0.25);
  const double bound = std::sqrt(3.0) * nh.longitudinal_factor() / (4.0 * nh.diagonal_factor());
  CHECK(free_surface_diagonal_strength_factor(nh) == Approx(bound).epsilon(1e-14));
  CHECK(free_surface_diagonal_strength_factor(nh) == Approx(1.0 / 3.0).epsilon(1e-14));
  // Small ν: the diagonals are too soft to out-pull the edge bar, nothing to weaken.
  CHECK(free_surface_diagonal_strength_factor(NayfehHefzy::from_poisson(0.1)) == 1.0);
}

TEST_CASE("diagonals to free-surface corners are weaker with the same rigidity and fracture work",
          "[lattice]") {
  const double lc = 5e-5, gf = 352.3, eps_p = 0.025;
  const double s = 1.0 / 3.0;
  SECTION("a free block: every diagonal to a face corner, none to an interior corner") {
    LatticeSpec spec = test::box(3, 3, 3, lc);
    spec.free_surface_calibration = true;
    const LatticeModel m = build_cubic_lattice(spec, test::pmma());
    const Network& net = m.network;
    int weakened = 0, bulk = 0;
    for (std::size_t b = 0; b < net.bars.size(); ++b) {
      // Fracture work ½·EA·ε_p·ε_r·L = G_f·A_f for every bar, weakened or not [docs/theory.md §2].
      const double work = 0.5 * net.bars.stiffness[b] * net.bars.peak_strain[b] *
                          net.bars.ultimate_strain[b] * net.bars.rest_length[b];
      CHECK(work == Approx(gf * net.bars.fracture_area[b]).epsilon(1e-12));
      if (net.bars.kind[b] != BarKind::diagonal) {
        CHECK(net.bars.peak_strain[b] == eps_p);
        continue;
      }
      const std::uint32_t c = net.bars.node_b[b];  // centre → corner
      const bool face = on_boundary(net.nodes.x[c], 0.0, 3 * lc) ||
                        on_boundary(net.nodes.y[c], 0.0, 3 * lc) ||
                        on_boundary(net.nodes.z[c], 0.0, 3 * lc);
      CHECK(net.bars.peak_strain[b] == Approx(face ? s * eps_p : eps_p).epsilon(1e-14));
      ++(face ? weakened : bulk);
    }
    // 27 modules × 8 diagonals; the 2 × 2 × 2 interior corner nodes have 8 diagonals each.
    CHECK(bulk == 64);
    CHECK(weakened == 27 * 8 - 64);
  }
  SECTION("mirror planes, plane-strain faces and held faces keep the bulk strength") {
    LatticeSpec spec = test::box(2, 2, 1, lc);
    spec.free_surface_calibration = true;
    spec.plane_strain = true;  // z faces held
    spec.symmetry.push_back({0, 0});
    spec.symmetry.push_back({1, 0});
    spec.held_faces.push_back({1, 1});
    const LatticeModel m = build_cubic_lattice(spec, test::pmma());
    const Network& net = m.network;
    for (std::size_t b = 0; b < net.bars.size(); ++b) {
      if (net.bars.kind[b] != BarKind::diagonal) continue;
      const bool free_face = std::abs(net.nodes.x[net.bars.node_b[b]] - 2 * lc) < 1e-12;
      CHECK(net.bars.peak_strain[b] == Approx(free_face ? s * eps_p : eps_p).epsilon(1e-14));
    }
  }
  SECTION("the faces of a single module layer are not a surface layer") {
    // A plane-stress plate one module thick: every node is on the faces z_min, z_max, which are
    // left as they are; only the diagonals to corners on its free x and y faces are weakened.
    LatticeSpec spec = test::box(3, 3, 1, lc);
    spec.free_surface_calibration = true;
    const LatticeModel m = build_cubic_lattice(spec, test::pmma());
    const Network& net = m.network;
    int weakened = 0;
    for (std::size_t b = 0; b < net.bars.size(); ++b) {
      if (net.bars.kind[b] != BarKind::diagonal) continue;
      const std::uint32_t c = net.bars.node_b[b];
      const bool edge =
          on_boundary(net.nodes.x[c], 0.0, 3 * lc) || on_boundary(net.nodes.y[c], 0.0, 3 * lc);
      CHECK(net.bars.peak_strain[b] == Approx(edge ? s * eps_p : eps_p).epsilon(1e-14));
      weakened += edge;
    }
    // Corner modules: 3 of their 4 corner columns (2 nodes each) on x or y faces; side modules 2.
    CHECK(weakened == 4 * 6 + 4 * 4);
  }
  SECTION("a bar one module across is all edge lines: every diagonal is weakened") {
    // Its y and z faces are both single layers: every corner node lies on an edge line of the two,
    // which only its diagonals' strength can hold on its side of a crack plane
    // (surface_calibration.hpp).
    LatticeSpec spec = test::box(3, 1, 1, lc);
    spec.free_surface_calibration = true;
    const LatticeModel m = build_cubic_lattice(spec, test::pmma());
    int weakened = 0;
    for (std::size_t b = 0; b < m.network.bars.size(); ++b) {
      const bool diagonal = m.network.bars.kind[b] == BarKind::diagonal;
      CHECK(m.network.bars.peak_strain[b] == Approx(diagonal ? s * eps_p : eps_p).epsilon(1e-14));
      weakened += diagonal;
    }
    CHECK(weakened == 3 * 8);
  }
  SECTION(
      "a single layer against a mirror plane stands for two layers: its free face is a surface") {
    // The quadrant (mirrors y_min, z_min) of a free 2 × 2 bar, 1 × 1 modules across: the
    // diagonals to corners on y_max or z_max are weakened, as in the whole 2 × 2 bar.
    LatticeSpec spec = test::box(3, 1, 1, lc);
    spec.free_surface_calibration = true;
    spec.symmetry = {{1, 0}, {2, 0}};
    const LatticeModel m = build_cubic_lattice(spec, test::pmma());
    const Network& net = m.network;
    int weakened = 0;
    for (std::size_t b = 0; b < net.bars.size(); ++b) {
      if (net.bars.kind[b] != BarKind::diagonal) continue;
      const std::uint32_t c = net.bars.node_b[b];
      const bool face = std::abs(net.nodes.y[c] - lc) < 1e-12 ||
                        std::abs(net.nodes.z[c] - lc) < 1e-12 ||
                        on_boundary(net.nodes.x[c], 0.0, 3 * lc);
      CHECK(net.bars.peak_strain[b] == Approx(face ? s * eps_p : eps_p).epsilon(1e-14));
      weakened += face;
    }
    // Per module, the 6 corners off the line y = z = 0; on it, the end modules' corner on x_min or
    // x_max (a free face).
    CHECK(weakened == 3 * 6 + 2);
  }
  SECTION("with compressive failure the diagonals keep the bulk strength") {
    // ε_pc = −c·ε_p follows ε_p: a weaker surface diagonal would crush early too.
    MaterialSpec mat = test::pmma();
    mat.law_settings = RochaBilinearLaw::Settings{1.0, 0.0, 8.0, 100.0};
    LatticeSpec spec = test::box(2, 2, 2, lc);
    spec.free_surface_calibration = true;
    const LatticeModel m = build_cubic_lattice(spec, mat);
    for (std::size_t b = 0; b < m.network.bars.size(); ++b) {
      CHECK(m.network.bars.peak_strain[b] == eps_p);
    }
  }
  SECTION("off unless the case asks for it (lattice.free_surface_calibration)") {
    const LatticeModel m = build_cubic_lattice(test::box(2, 2, 2, lc), test::pmma());
    for (std::size_t b = 0; b < m.network.bars.size(); ++b) {
      CHECK(m.network.bars.peak_strain[b] == eps_p);
    }
  }
  SECTION("a cut-out's wall is a free surface") {
    LatticeSpec spec = test::box(3, 3, 1, lc);
    spec.free_surface_calibration = true;
    spec.plane_strain = true;
    spec.symmetry = {{0, 0}, {0, 1}, {1, 0}, {1, 1}};  // no outer free face
    CutoutSpec hole;
    hole.min = {lc, lc, -1.0};
    hole.max = {2 * lc, 2 * lc, 1.0};
    spec.cutouts.push_back(hole);
    const LatticeModel m = build_cubic_lattice(spec, test::pmma());
    const Network& net = m.network;
    int weakened = 0;
    for (std::size_t b = 0; b < net.bars.size(); ++b) {
      if (net.bars.kind[b] != BarKind::diagonal) continue;
      const std::uint32_t c = net.bars.node_b[b];
      const double x = net.nodes.x[c] / lc, y = net.nodes.y[c] / lc;
      const bool rim = x > 0.5 && x < 2.5 && y > 0.5 && y < 2.5;  // the 4 hole corners (1|2, 1|2)
      CHECK(net.bars.peak_strain[b] == Approx(rim ? s * eps_p : eps_p).epsilon(1e-14));
      weakened += rim;
    }
    // Each of the hole's 4 corner columns (2 nodes through z) has 3 kept modules around it, each
    // with one diagonal to each of the 2 nodes: 4 × 2 × 3.
    CHECK(weakened == 24);
  }
}
