// The quasi-static route (solver/quasi_static.hpp) against exact linear statics and the fracture
// energy of the bar law, and against slow explicit loading (the fast route must agree with it).
#include <catch2/catch.hpp>
#include <cmath>

#include "../../constitutive/nayfeh_hefzy.hpp"
#include "../../solver/quasi_static.hpp"
#include "../../solver/simulation.hpp"
#include "../../solver/stiffness.hpp"
#include "../test_models.hpp"

using namespace ldem;

namespace {

const double kE = 3.24e9;

PrescribedMotion motion(const LatticeModel& m, const std::string& face, int comp,
                        double displacement) {
  PrescribedMotion pm;
  pm.name = face;
  pm.nodes = m.node_sets.at(face);
  pm.component = comp;
  pm.kind = PrescribedMotion::Kind::displacement;
  pm.value = displacement;
  return pm;
}

// The prismatic block of the explicit test (dynamics_test.cpp): 6 modules, octant with three mirror
// planes, a weak crack plane at x ∈ [3, 3.5]·Lc made by G_f with ε_p from the failure factor,
// tougher grip layers; pulled at x_max.
struct WeakPlaneBlock {
  double lc = 5e-5, gf = 352.3, weak_gf = 0.5 * 352.3;
  int n = 3;
  LatticeModel model;
  std::vector<PrescribedMotion> bc;
  explicit WeakPlaneBlock(const BarLawSettings& law = {}) {
    MaterialSpec mat = test::weak_plane_pmma(lc, gf, weak_gf);
    mat.law_settings = law;
    LatticeSpec spec = test::box(6, n, n, lc);
    for (int axis = 0; axis < 3; ++axis) spec.symmetry.push_back({axis, 0});
    model = build_cubic_lattice(spec, mat);
    bc = test::mirror_motions(model, PrescribedMotion::Kind::displacement);
    bc.push_back(motion(model, "x_max", 0, 1.0));
  }
  // The law's dissipation in the bars of the weak plane.
  [[nodiscard]] double plane_dissipation(const State& state) const {
    const Network& net = model.network;
    const Bars& bars = net.bars;
    double plane = 0.0;
    visit_bar_law(bars.law_settings, [&](const auto& kernel) {
      for (std::size_t b = 0; b < bars.size(); ++b) {
        const double mx = 0.5 * (net.nodes.x[bars.node_a[b]] + net.nodes.x[bars.node_b[b]]);
        if (mx > 2.95 * lc && mx < 3.55 * lc && bars.kind[b] != BarKind::mirror) {
          const auto bar =
              kernel.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
          plane += bar.dissipated_energy(BarHistory{state.max_strain[b], 0.0}, bars.rest_length[b]);
        }
      }
    });
    return plane;
  }
};

}  // namespace

TEST_CASE("quasi-static solution of an elastic network equals the direct static solve",
          "[solver][quasi_static]") {
  // Clamped at x_min, x_max pulled in x and y; the strains stay far below ε_p, so every step is
  // linear and the secant iteration must reproduce K u = f with the same constraints exactly
  // (up to the factorisation's round-off: 1e-9 relative).
  const LatticeModel m = build_cubic_lattice(test::box(6, 3, 2, 5e-5), test::pmma());
  std::vector<PrescribedMotion> bc;
  for (int c = 0; c < 3; ++c) bc.push_back(motion(m, "x_min", c, 0.0));
  bc.push_back(motion(m, "x_max", 0, 1.0));
  bc.push_back(motion(m, "x_max", 1, 0.5));
  QuasiStaticSettings s;
  s.steps = 3;
  s.control_nodes = m.node_sets.at("x_max");
  s.control_component = 0;
  s.final_control = 5e-9;  // ε ~ 2e-5, ε_p = 0.025
  QuasiStaticSolver qs(m.network, s, bc, {}, {});
  QuasiStaticStep last;
  while (!qs.finished()) last = qs.advance();
  CHECK(last.converged);
  CHECK(last.load_factor == Approx(5e-9).epsilon(1e-12));

  std::vector<std::pair<int, double>> prescribed;
  for (const PrescribedMotion& pm : bc) {
    for (std::uint32_t n : pm.nodes) {
      prescribed.emplace_back(3 * static_cast<int>(n) + pm.component, pm.value * 5e-9);
    }
  }
  const auto K = assemble_stiffness(m.network);
  const StaticSolution exact =
      solve_static(K, prescribed, Eigen::VectorXd::Zero(3 * m.network.nodes.size()));
  double err = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < m.network.nodes.size(); ++i) {
    const double u[3] = {qs.state().x[i] - m.network.nodes.x[i],
                         qs.state().y[i] - m.network.nodes.y[i],
                         qs.state().z[i] - m.network.nodes.z[i]};
    for (int c = 0; c < 3; ++c) {
      err = std::max(err, std::abs(u[c] - exact.u[3 * static_cast<Eigen::Index>(i) + c]));
      scale = std::max(scale, std::abs(exact.u[3 * static_cast<Eigen::Index>(i) + c]));
    }
  }
  CHECK(err <= 1e-9 * scale);
  // Reaction on the pulled face against the static solve's.
  double rx = 0.0;
  for (std::uint32_t n : m.node_sets.at("x_max")) rx += exact.reaction[3 * n];
  CHECK(qs.reading().reaction[3] == Approx(rx).epsilon(1e-9));
  // Linear: the work equals the stored energy, nothing is dissipated.
  CHECK(qs.ledger().fracture == Approx(0.0).margin(1e-9 * qs.ledger().external_work));
}

TEST_CASE("quasi-static pull to failure dissipates the crack plane's G_f A",
          "[solver][quasi_static][fracture]") {
  // The prismatic block of the explicit test (dynamics_test.cpp: 6 modules, octant with three
  // mirror planes, a weak crack plane at x ∈ [3, 3.5]·Lc made by G_f with ε_p from the failure
  // factor, tougher grip layers), now loaded quasi-statically by the grip displacement.  The
  // crack-plane bars must dissipate G_f·A (10%, the tolerance; the law's own energy per
  // bar).  Work − stored is never below the law's dissipation (no energy made); it is above it by
  // what the grip's displacement control cannot follow: the load drops from its peak within a
  // step (the block snaps back locally as the plane's bars soften), and the elastic energy
  // released in that jump — dissipated dynamically in a real test — is the difference (measured:
  // W − U = 1.75 G_f·A against 1.08 G_f·A for the law's dissipation).  Under a CMOD-type control
  // that follows the softening, the two agree (validation/quasi_static).  Every registered law,
  // with its defaults (constitutive/law_registry.hpp).
  for (const LawInfo& law : law_registry()) {
    INFO("law " << law.name);
    const WeakPlaneBlock block(law.defaults);
    const double lc = block.lc, weak_gf = block.weak_gf;
    const int n = block.n;
    const LatticeModel& m = block.model;
    const std::vector<PrescribedMotion>& bc = block.bc;
    QuasiStaticSettings s;
    s.steps = 400;
    s.control_nodes = m.node_sets.at("x_max");
    s.control_component = 0;
    s.final_control = 0.15 * 6 * lc;  // past ε_u of the weak plane's bars (0.06 linear, 0.105 exp.)
    QuasiStaticSolver qs(m.network, s, bc, {}, {});
    while (!qs.finished()) qs.advance();
    const double plane = block.plane_dissipation(qs.state());
    const double expected = weak_gf * n * n * lc * lc;
    const EnergyLedger& e = qs.ledger();
    INFO("crack plane " << plane / expected << ", law total " << e.fracture_law / expected
                        << ", W - U " << e.fracture / expected << " of G_f A");
    CHECK(plane == Approx(expected).epsilon(0.10));
    // 1e-6 of the work: the round-off of 400 trapezoidal increments, far below any snap loss.
    CHECK(e.fracture >= e.fracture_law - 1e-6 * e.max_external_work);
    // And the law's total stays within the mechanism bound of the explicit test (corner nodes
    // detached by their x-edge bars: at most 2·c_A more).
    CHECK(e.fracture_law <= (1.0 + 2.0 * fracture_area_coefficient()) * expected);
    // The reaction has fallen to (nearly) nothing: the block is cut.
    CHECK(std::abs(qs.reading().reaction.back()) < 1e-3 * kE * n * n * lc * lc * 0.025);
    WARN("quasi-static, " << law.name << ": crack-plane bars " << plane / expected
                          << " G_f A, all bars " << e.fracture_law / expected << " G_f A");
  }
}

TEST_CASE("quasi-static event steps change nothing where no bar peaks, and keep the energy bound",
          "[solver][quasi_static][fracture]") {
  // event_bars = 1 (QuasiStaticSettings): a step is split where the next bar reaches its peak
  // strain.  (1) An elastic pull (no bar near ε_p) has no event: the same bits as equal steps.
  // (2) The block pull of the test above in 10 steps with events: W − U stays at or above the law's
  // dissipation (1e-6 of the work, as above) and the plane dissipates G_f·A within 10 %, as with
  // 400 equal steps.  That the events make a softening lattice's curve independent of the
  // increment is shown on an L-panel in validation/quasi_static/event_steps (too slow here).
  {
    const LatticeModel m = build_cubic_lattice(test::box(6, 3, 2, 5e-5), test::pmma());
    std::vector<PrescribedMotion> bc;
    for (int c = 0; c < 3; ++c) bc.push_back(motion(m, "x_min", c, 0.0));
    bc.push_back(motion(m, "x_max", 0, 1.0));
    auto run = [&](int event_bars) {
      QuasiStaticSettings s;
      s.steps = 4;
      s.event_bars = event_bars;
      s.control_nodes = m.node_sets.at("x_max");
      s.control_component = 0;
      s.final_control = 5e-9;
      QuasiStaticSolver qs(m.network, s, bc, {}, {});
      while (!qs.finished()) qs.advance();
      return qs.reading().reaction.back();
    };
    CHECK(run(1) == run(0));
  }
  const WeakPlaneBlock block;
  const double lc = block.lc, weak_gf = block.weak_gf;
  const int n = block.n;
  const LatticeModel& m = block.model;
  const std::vector<PrescribedMotion>& bc = block.bc;
  QuasiStaticSettings s;
  s.steps = 10;
  s.event_bars = 1;
  s.control_nodes = m.node_sets.at("x_max");
  s.control_component = 0;
  s.final_control = 0.15 * 6 * lc;
  QuasiStaticSolver qs(m.network, s, bc, {}, {});
  while (!qs.finished()) qs.advance();
  const double plane = block.plane_dissipation(qs.state());
  const double expected = weak_gf * n * n * lc * lc;
  const EnergyLedger& e = qs.ledger();
  INFO("crack plane " << plane / expected << " G_f A; law " << e.fracture_law / expected
                      << ", W - U " << e.fracture / expected);
  CHECK(plane == Approx(expected).epsilon(0.10));
  CHECK(e.fracture >= e.fracture_law - 1e-6 * e.max_external_work);
}

TEST_CASE("quasi-static solver refuses what it cannot scale or solve", "[solver][quasi_static]") {
  const LatticeModel m = build_cubic_lattice(test::box(3, 2, 1, 5e-5), test::pmma());
  QuasiStaticSettings s;
  s.control_nodes = m.node_sets.at("x_max");
  s.final_control = 1e-6;
  PrescribedMotion pull = motion(m, "x_max", 0, 1.0);
  // A velocity cannot be scaled by a load factor.
  PrescribedMotion v = pull;
  v.kind = PrescribedMotion::Kind::velocity;
  std::vector<PrescribedMotion> clamp;
  for (int c = 0; c < 3; ++c) clamp.push_back(motion(m, "x_min", c, 0.0));
  auto with = [&](PrescribedMotion extra) {
    auto bc = clamp;
    bc.push_back(extra);
    return bc;
  };
  CHECK_THROWS_WITH(QuasiStaticSolver(m.network, s, with(v), {}, {}),
                    Catch::Contains("prescribes a velocity"));
  // Nothing to scale.
  CHECK_THROWS_WITH(QuasiStaticSolver(m.network, s, clamp, {}, {}),
                    Catch::Contains("loading pattern is empty"));
  // Rigid-body modes left free (only x fixed at x_min).
  CHECK_THROWS_WITH(QuasiStaticSolver(m.network, s, {motion(m, "x_min", 0, 0.0), pull}, {}, {}),
                    Catch::Contains("singular"));
  // A control the pattern does not move: the y displacement of the pulled face, with y fixed.
  QuasiStaticSettings sy = s;
  sy.control_component = 1;
  auto bc = with(pull);
  bc.push_back(motion(m, "x_max", 1, 0.0));
  CHECK_THROWS(QuasiStaticSolver(m.network, sy, bc, {}, {}));
}
