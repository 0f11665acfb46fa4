// A crack plane reaching free faces and edges dissipates G_f per unit area, as in the interior:
// the free-surface diagonals' strength (lattice/surface_calibration.hpp, docs/theory.md §2) keeps
// the surface nodes of the crack plane on their side.
#include <catch2/catch.hpp>
#include <cmath>

#include "../../solver/quasi_static.hpp"
#include "../../solver/simulation.hpp"
#include "../test_models.hpp"

using namespace ldem;

namespace {

const double kE = 3.24e9, kRho = 1190.0;
const double kC0 = std::sqrt(kE / kRho);

struct CrackPlaneRun {
  double total = 0.0;     // Σ_bars the law's dissipated energy / (G_f,weak·A)
  double crossing = 0.0;  // the same over the bars that cross the crack plane x = 3.25·Lc
  int broken_off_plane =
      0;  // broken bars on one side of the crack plane, not lying in its node planes
  int broken_in_node_planes = 0;  // broken bars lying in the node planes x = 3·Lc or 3.5·Lc
  double ledger = 0.0;            // the ledger's fracture term / (G_f,weak·A)
  // The rest of `total`: unbroken bars off the plane that have softened, on the side x ≤ 3·Lc of
  // its corner-node plane (the x-edge bars 2→3 holding it) and beyond its centre plane x ≥ 3.5·Lc.
  double softened_behind = 0.0, softened_ahead = 0.0;
};

// The weak-plane bar of tests/solver/dynamics_test.cpp (6 modules along x, mirror at x_min, a plane
// x ∈ [3, 3.5]·Lc of plane_toughness_ratio·G_f, tough grip x ≥ 4.5·Lc, pulled at x_max), with a
// cross-section of ny × nz modules whose lateral faces are free except the mirror planes
// `lateral_mirrors`.  ε_p comes from the failure factor, so the plane's strength is
// √plane_toughness_ratio of the bulk's.
struct WeakPlaneBar {
  static constexpr double lc = 5e-5, gf = 352.3;
  LatticeModel model;
  double expected = 0.0;  // G_f,weak·A [J]
  std::vector<PrescribedMotion> mirrors;
  WeakPlaneBar(int ny, int nz, bool plane_strain, const std::vector<SymmetrySpec>& lateral_mirrors,
               double plane_toughness_ratio) {
    const double weak_gf = plane_toughness_ratio * gf;
    const MaterialSpec mat = test::weak_plane_pmma(lc, gf, weak_gf);
    LatticeSpec spec = test::box(6, ny, nz, lc);
    spec.plane_strain = plane_strain;
    spec.free_surface_calibration = true;
    spec.symmetry.push_back({0, 0});
    for (const SymmetrySpec& mirror : lateral_mirrors) spec.symmetry.push_back(mirror);
    spec.held_faces.push_back({0, 1});  // the grip x_max is pulled along x (as a case file says)
    model = build_cubic_lattice(spec, mat);
    expected = weak_gf * ny * nz * lc * lc;
    mirrors = test::mirror_motions(model);
  }

  // The law's dissipated energy of every bar from the history ε_max, by class.
  [[nodiscard]] CrackPlaneRun account(const std::vector<double>& max_strain) const {
    CrackPlaneRun r;
    const Network& net = model.network;
    for (std::size_t b = 0; b < net.bars.size(); ++b) {
      const double dissipated =
          net.bars.law(b).dissipated_energy(max_strain[b], net.bars.rest_length[b]);
      r.total += dissipated / expected;
      if (net.bars.kind[b] == BarKind::mirror) continue;
      const double xa = net.nodes.x[net.bars.node_a[b]] / lc,
                   xb = net.nodes.x[net.bars.node_b[b]] / lc;
      if ((xa - 3.25) * (xb - 3.25) < 0.0) {
        r.crossing += dissipated / expected;
      } else if (max_strain[b] < net.bars.ultimate_strain[b]) {
        (std::max(xa, xb) < 3.25 ? r.softened_behind : r.softened_ahead) += dissipated / expected;
      } else if (max_strain[b] >= net.bars.ultimate_strain[b]) {
        const bool in_node_plane =
            std::abs(xa - xb) < 1e-9 && (std::abs(xa - 3.0) < 1e-9 || std::abs(xa - 3.5) < 1e-9);
        // Off the plane: the x-edge bars 2→3 and diagonals 2.5→3 that hold the corner-node plane
        // x = 3·Lc on its side (a detached node breaks them), or bars beyond the centre plane.
        ++(in_node_plane ? r.broken_in_node_planes : r.broken_off_plane);
      }
    }
    return r;
  }
};

// The explicit route: pulled slowly at x_max with light damping.
CrackPlaneRun pull_apart(int ny, int nz, bool plane_strain,
                         const std::vector<SymmetrySpec>& lateral_mirrors,
                         double plane_toughness_ratio = 0.5) {
  const WeakPlaneBar bar(ny, nz, plane_strain, lateral_mirrors, plane_toughness_ratio);
  const LatticeModel& m = bar.model;
  const double length = 6 * WeakPlaneBar::lc;
  const double v = 0.02 * kC0 * 0.025;
  SolverSettings s;
  s.damping = 0.05 * kC0 / length;
  if (plane_strain) s.fixed_component = {false, false, true};
  std::vector<PrescribedMotion> bc = bar.mirrors;
  PrescribedMotion grip;
  grip.name = "x_max";
  grip.nodes = m.node_sets.at("x_max");
  grip.component = 0;
  grip.value = v;
  grip.ramp_time = 5 * length / kC0;
  bc.push_back(grip);
  Simulation sim(m.network, s, bc, {}, {}, 1);
  const double end = 3.0 * 0.06 * length / v;
  while (sim.state().time < end) REQUIRE(sim.step());
  sim.measure();
  CrackPlaneRun r = bar.account(sim.state().max_strain);
  r.ledger = sim.last_ledger().fracture / bar.expected;
  return r;
}

// The quasi-static route (solver/quasi_static.hpp): no inertia, so no wave can break a bar.  The
// control is the crack plane's opening, the mean x-displacement of its centre-node plane
// x = 3.5·Lc minus that of its corner-node plane x = 3·Lc, which grows monotonically through the
// rupture where the grip's displacement would snap back; 200 equal steps to 0.5·Lc, past ε_u of
// every crossing bar (the calibrated surface diagonals: ε_u = 8.4·ε_p,weak).  `ledger` is W − U.
CrackPlaneRun pull_apart_quasi_statically(int ny, int nz, bool plane_strain,
                                          const std::vector<SymmetrySpec>& lateral_mirrors,
                                          double plane_toughness_ratio) {
  const WeakPlaneBar bar(ny, nz, plane_strain, lateral_mirrors, plane_toughness_ratio);
  const LatticeModel& m = bar.model;
  const double lc = WeakPlaneBar::lc;
  std::vector<PrescribedMotion> bc = bar.mirrors;
  PrescribedMotion grip;
  grip.name = "x_max";
  grip.nodes = m.node_sets.at("x_max");
  grip.component = 0;
  grip.value = 1.0;
  bc.push_back(grip);
  for (PrescribedMotion& pm : bc) pm.kind = PrescribedMotion::Kind::displacement;
  QuasiStaticSettings s;
  s.steps = 200;
  if (plane_strain) s.fixed_component = {false, false, true};
  const Nodes& nodes = m.network.nodes;
  for (std::uint32_t n = 0; n < nodes.size(); ++n) {
    if (std::abs(nodes.x[n] - 3.5 * lc) < 1e-6 * lc) s.control_nodes.push_back(n);
    if (std::abs(nodes.x[n] - 3.0 * lc) < 1e-6 * lc) s.control_reference.push_back(n);
  }
  s.control_component = 0;
  s.final_control = 0.5 * lc;
  QuasiStaticSolver qs(m.network, s, bc, {}, {});
  while (!qs.finished()) qs.advance();
  CrackPlaneRun r = bar.account(qs.state().max_strain);
  r.ledger = qs.ledger().fracture / bar.expected;
  return r;
}

}  // namespace

TEST_CASE("a crack plane across free faces and edges dissipates G_f per unit area",
          "[solver][fracture][slow]") {
  // Bars of n × n free cross-sections (every crack node of the outer ring on a face, four on the
  // edge lines).  Before the free-surface calibration the corner nodes of the plane on the free
  // faces slid inwards and broke their single x-edge bar 2→3 (and, on the edge lines, their
  // diagonal to 2.5): 1.86, 1.32 and 1.16 G_f·A (law) for n = 2, 4 and 8.  With it (measured):
  // 1.0000, 1.021 and 1.021.  The bound 3% is the target for any crack plane [docs/theory.md §2];
  // it covers the bars next to the plane that soften without breaking (n = 4 and 8: 2.1%).  The
  // n = 6 bar, which misses it, is in the next test case; a cross-section one module across in
  // its own test case below.
  struct Geometry {
    const char* name;
    int ny, nz;
    bool plane_strain;
  };
  for (const Geometry& g : {Geometry{"2x2 block", 2, 2, false}, Geometry{"4x4 block", 4, 4, false},
                            Geometry{"8x8 block", 8, 8, false}}) {
    const CrackPlaneRun r = pull_apart(g.ny, g.nz, g.plane_strain, {});
    INFO(g.name << ": all bars " << r.total << ", crossing bars " << r.crossing
                << ", softened behind / ahead " << r.softened_behind << " / " << r.softened_ahead
                << ", broken off the plane " << r.broken_off_plane << ", in its node planes "
                << r.broken_in_node_planes << ", ledger " << r.ledger << " G_f A");
    CHECK(r.broken_off_plane == 0);
    CHECK(r.broken_in_node_planes == 0);
    // Every crossing bar breaks and their fracture areas add up to A [docs/theory.md §2]: exact up
    // to the rounding of the sums (measured 1.0000 in each geometry).
    CHECK(r.crossing == Approx(1.0).epsilon(1e-6));
    CHECK(r.total == Approx(1.0).epsilon(0.03));
    WARN(g.name << ": crack plane dissipates " << r.total << " G_f A (ledger " << r.ledger << ")");
  }
}

TEST_CASE("the surface nodes of a crack plane stay on their side at a free edge and in a plate",
          "[solver][fracture][slow]") {
  // The octant of cases/04's bar (3 × 3 modules, mirrors y_min and z_min: the crack plane crosses
  // the free edge y_max ∩ z_max and two free faces), the free 6 × 6 bar it is the octant of, and a
  // plane-strain plate one module thick (free y faces, the z faces held by plane strain).  Before
  // the calibration the x-edge bars 2→3 of every free-face node broke (octant 8 bars, 1.172 G_f·A;
  // plate 4, 1.227).  Now none does, and every crossing bar dissipates exactly its G_f·A_f.  Their
  // totals (measured 1.053, 1.052 and 1.036) are not within the 3% target and are reported, not
  // asserted: once the plane's x-bars have broken it hangs on its diagonals, the calibrated
  // surface ones soften first, and the interior ligament left carrying the load softens the bulk
  // bars in series with it without breaking them (6 × 6: the x-edge bars 2→3 behind the plane
  // 3.4%, the bars beyond its centre plane 1.9%); in the plate the rupture's waves break one centre
  // bar lying in the centre plane x = 3.5·Lc [docs/theory.md §2].  Both belong to the
  // explicit rupture (its waves, its finite rotations): pulled quasi-statically the octant
  // dissipates 1.0016 and the plate 1.0000 (the last test case).  The interior reference (mirrors
  // on every lateral face) is exact.
  const CrackPlaneRun edge = pull_apart(3, 3, false, {{1, 0}, {2, 0}});
  const CrackPlaneRun full = pull_apart(6, 6, false, {});
  const CrackPlaneRun plate = pull_apart(4, 1, true, {});
  const CrackPlaneRun interior = pull_apart(2, 2, false, {{1, 0}, {1, 1}, {2, 0}, {2, 1}});
  INFO("octant " << edge.total << " (softened behind / ahead " << edge.softened_behind << " / "
                 << edge.softened_ahead << ", broken off the plane " << edge.broken_off_plane
                 << "), 6x6 " << full.total << " (" << full.softened_behind << " / "
                 << full.softened_ahead << ", " << full.broken_off_plane << "), plate "
                 << plate.total << " (" << plate.softened_behind << " / " << plate.softened_ahead
                 << ", " << plate.broken_off_plane << "), interior " << interior.total << " ("
                 << interior.broken_off_plane << ")");
  for (const CrackPlaneRun* r : {&edge, &full, &plate, &interior}) {
    CHECK(r->broken_off_plane == 0);
    CHECK(r->crossing == Approx(1.0).epsilon(1e-6));
  }
  // The octant's two mirror planes stand for the other seven octants: it dissipates what the
  // whole 6 × 6 bar does per unit area (measured 1.0525 and 1.0523; the two models differ only by
  // the order of sums and the mirror constraints' rounding): 0.1%.
  CHECK(edge.total == Approx(full.total).epsilon(1e-3));
  // The interior plane was exact before and must stay so (measured 1.0000): 0.1%.
  CHECK(interior.total == Approx(1.0).epsilon(1e-3));
  WARN("crack plane: octant (free edge) "
       << edge.total << " G_f A (ledger " << edge.ledger << "), free 6x6 " << full.total
       << " (ledger " << full.ledger << "), plane-strain plate " << plate.total << " (ledger "
       << plate.ledger << "), interior " << interior.total << " (ledger " << interior.ledger
       << ")");
}

TEST_CASE("a crack plane whose neighbours stay elastic dissipates G_f per unit area at free faces",
          "[solver][fracture][slow]") {
  // The same bars with a quarter-toughness plane (strength ½ of the bulk's instead of 1/√2).  With
  // the half-toughness plane above, the crossing bars dissipate exactly G_f·A but the bulk bars in
  // series with the plane's last interior ligament reach their own ε_p (√2 times the plane's) and
  // soften without breaking: 6 × 6 and octant 1.052, against 1.000 for a plane that opens
  // uniformly (interior) [docs/theory.md §2].  That is the bulk's share, not the plane's; here the
  // bulk stays elastic and what is left is the free-surface calibration's own account.  Measured
  // (all bars / G_f·A; ledger): 4 × 4 1.0000 (1.0069), 6 × 6 1.0012 (1.0125), 8 × 8 1.0102
  // (1.0197), octant of cases/04 1.0016 (1.0125), plane-stress slab 4 × 1 (its single-layer z
  // faces uncalibrated) 1.0022 (1.0229); without the calibration 1.19, 1.12, 1.08, 1.12 and 1.41
  // (the surface nodes detach).  3% is the target for any crack plane, for the law's
  // account and the ledger alike (the ledger adds the scheme's dissipation of snapping bars,
  // 0.7–2%).  Not here: the plane-strain plate 4 × 1, 1.035 whatever the plane's toughness,
  // because the rupture's waves break one centre bar lying in the plane's centre plane
  // x = 3.5·Lc; its quasi-static figure is asserted in the last test case.
  struct Geometry {
    const char* name;
    int ny, nz;
    std::vector<SymmetrySpec> mirrors;
  };
  const std::vector<Geometry> geometries = {{"4x4 block", 4, 4, {}},
                                            {"6x6 block", 6, 6, {}},
                                            {"8x8 block", 8, 8, {}},
                                            {"octant of cases/04", 3, 3, {{1, 0}, {2, 0}}},
                                            {"plane-stress slab 4x1", 4, 1, {}}};
  for (const Geometry& g : geometries) {
    const CrackPlaneRun r = pull_apart(g.ny, g.nz, false, g.mirrors, 0.25);
    INFO(g.name << ": all bars " << r.total << ", crossing bars " << r.crossing
                << ", softened behind / ahead " << r.softened_behind << " / " << r.softened_ahead
                << ", broken off the plane " << r.broken_off_plane << ", in its node planes "
                << r.broken_in_node_planes << ", ledger " << r.ledger << " G_f A");
    CHECK(r.broken_off_plane == 0);
    CHECK(r.broken_in_node_planes == 0);
    CHECK(r.crossing == Approx(1.0).epsilon(1e-6));
    CHECK(r.total == Approx(1.0).epsilon(0.03));
    CHECK(r.ledger == Approx(1.0).epsilon(0.03));
    WARN(g.name << ", quarter-toughness plane: " << r.total << " G_f A (ledger " << r.ledger
                << ")");
  }
}

TEST_CASE("a crack plane across a bar one module across dissipates G_f per unit area",
          "[solver][fracture][slow]") {
  // A cross-section of a single module: every corner node of the plane lies on an edge line (one
  // diagonal on each side of the plane, an x-edge bar of weight ¼), as on the edge lines of the
  // n × n bars above, and the bound s ≤ 3/(8δ) is the same [docs/theory.md §2].  Its two pairs of
  // faces used to be left uncalibrated as single module layers; then (measured, all bars / G_f·A)
  // 5.03 with the half-toughness plane (every x-bar along the bar breaks: once the plane's x-bars
  // are gone, its four diagonals hold more than the bulk x-bars can carry) and 2.19 with the
  // quarter one (the four x-edge bars 2→3 break, the nodes detach).  Calibrated: 1.0000 for both.
  // The same bar with mirrors on y_min and z_min stands for the free 2 × 2 bar (1.0000), which it
  // missed while its faces counted as single layers (1.83 and 1.60); now 1.0003 and 1.0000.  3% is
  // the target for any crack plane.
  struct Geometry {
    const char* name;
    std::vector<SymmetrySpec> mirrors;
  };
  for (const double toughness : {0.5, 0.25}) {
    for (const Geometry& g :
         {Geometry{"1x1 bar", {}}, Geometry{"quadrant of the 2x2 bar", {{1, 0}, {2, 0}}}}) {
      const CrackPlaneRun r = pull_apart(1, 1, false, g.mirrors, toughness);
      INFO(g.name << ", plane of " << toughness << " G_f: all bars " << r.total
                  << ", crossing bars " << r.crossing << ", softened behind / ahead "
                  << r.softened_behind << " / " << r.softened_ahead << ", broken off the plane "
                  << r.broken_off_plane << ", in its node planes " << r.broken_in_node_planes
                  << ", ledger " << r.ledger << " G_f A");
      CHECK(r.broken_off_plane == 0);
      CHECK(r.broken_in_node_planes == 0);
      CHECK(r.crossing == Approx(1.0).epsilon(1e-6));
      CHECK(r.total == Approx(1.0).epsilon(0.03));
      WARN(g.name << ", plane of " << toughness << " G_f: " << r.total << " G_f A (ledger "
                  << r.ledger << ")");
    }
  }
}

TEST_CASE("crack planes at free faces dissipate G_f per unit area when pulled quasi-statically",
          "[solver][fracture][slow]") {
  // The plane-strain plate 4 × 1 (free y faces) of the test cases above, whose explicit pull
  // dissipates 1.036 G_f·A: when the plane's interior diagonals snap, the energy they release
  // becomes kinetic (0.17–0.36 G_f·A at its peak, below 0.7% before the first bar breaks), and its
  // waves break one centre bar lying in the plane's centre plane x = 3.5·Lc.  That is the
  // rupture's own dynamics, not the loading's: pulled 2, 4, 8 and 16 times slower the plate
  // dissipates 1.037, 1.035, 1.036 and 1.041 (the quarter plane 1.035 at every rate) with the same
  // kinetic energy after the rupture [docs/theory.md §2].  A check of the calibration must
  // therefore measure the quasi-static rupture itself, with no kinetic energy at all: the
  // quasi-static route following the plane's opening past the snaps.  On the plate's symmetric
  // half (mirror y_min; the explicit run stays symmetric: the half dissipates 1.0355, the whole
  // 1.0356) it gives 1.0000 with the half- and the quarter-toughness plane, no bar broken off the
  // plane; without the calibration 1.106 and 1.174 (the free-face nodes detach, their x-edge bars
  // 2→3 break).  The octant of cases/04 (explicit: 1.053 with the half plane, the bulk bars next to
  // the plane softening) gives 1.0016 and 1.0000; without the calibration 1.085 and 1.108.  3% is
  // the target for any crack plane; W − U (the ledger) adds what the snaps within each step
  // release, 2–3%.
  struct Geometry {
    const char* name;
    int ny, nz;
    bool plane_strain;
    std::vector<SymmetrySpec> mirrors;
  };
  const std::vector<Geometry> geometries = {
      {"half of the plane-strain plate 4x1", 2, 1, true, {{1, 0}}},
      {"octant of cases/04", 3, 3, false, {{1, 0}, {2, 0}}}};
  for (const Geometry& g : geometries) {
    for (const double toughness : {0.5, 0.25}) {
      const CrackPlaneRun r =
          pull_apart_quasi_statically(g.ny, g.nz, g.plane_strain, g.mirrors, toughness);
      INFO(g.name << ", plane of " << toughness << " G_f: all bars " << r.total
                  << ", crossing bars " << r.crossing << ", softened behind / ahead "
                  << r.softened_behind << " / " << r.softened_ahead << ", broken off the plane "
                  << r.broken_off_plane << ", in its node planes " << r.broken_in_node_planes
                  << ", W - U " << r.ledger << " G_f A");
      CHECK(r.broken_off_plane == 0);
      CHECK(r.broken_in_node_planes == 0);
      CHECK(r.crossing == Approx(1.0).epsilon(1e-6));
      CHECK(r.total == Approx(1.0).epsilon(0.03));
      WARN(g.name << ", quasi-static, plane of " << toughness << " G_f: " << r.total
                  << " G_f A (W - U " << r.ledger << ")");
    }
  }
}
