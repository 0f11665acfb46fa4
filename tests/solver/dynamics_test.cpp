// The integrator against theory: critical time step, wave speeds, energy conservation and
// closure through fracture, fracture energy per crack area, thread-count independence.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <queue>
#include <random>

#include "../../constitutive/nayfeh_hefzy.hpp"
#include "../../solver/simulation.hpp"
#include "../../solver/time_step.hpp"
#include "../test_models.hpp"

using namespace ldem;

namespace {

const double kE = 3.24e9, kRho = 1190.0;
const double kC0 = std::sqrt(kE / kRho);  // bar-wave speed √(E/ρ)

PrescribedMotion fix(const LatticeModel& m, const std::string& face, int comp) {
  PrescribedMotion pm;
  pm.name = face;
  pm.nodes = m.node_sets.at(face);
  pm.component = comp;
  return pm;
}

LatticeSpec with_mirrors(LatticeSpec spec, std::initializer_list<std::pair<int, int>> planes) {
  for (auto [axis, side] : planes) spec.symmetry.push_back({axis, side});
  return spec;
}

PrescribedMotion pull(const LatticeModel& m, const std::string& face, int comp, double v,
                      double ramp) {
  PrescribedMotion pm = fix(m, face, comp);
  pm.value = v;
  pm.ramp_time = ramp;
  return pm;
}

// Mean velocity component `comp` of the corner nodes in the plane x = i·Lc.
double plane_velocity(const Simulation& sim, int comp, double x, double lc) {
  const State& s = sim.state();
  const auto& v = comp == 0 ? s.vx : (comp == 1 ? s.vy : s.vz);
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::abs(sim.network().nodes.x[i] - x) < 1e-6 * lc) {
      sum += v[i];
      ++n;
    }
  }
  return sum / n;
}

// Speed of a velocity step front: the times at which two stations reach half the imposed
// velocity, and the distance between them.
double front_speed(Simulation& sim, double v0, double x1, double x2, double lc) {
  double t1 = -1.0, t2 = -1.0;
  double prev1 = 0.0, prev2 = 0.0, tprev = 0.0;
  while (t2 < 0.0 && sim.state().step < 200000) {
    sim.step();
    const double t = sim.state().time;
    const double a = plane_velocity(sim, 0, x1, lc), b = plane_velocity(sim, 0, x2, lc);
    // Linear interpolation of the crossing of v0/2 between two steps.
    if (t1 < 0.0 && a >= 0.5 * v0) t1 = tprev + (0.5 * v0 - prev1) / (a - prev1) * (t - tprev);
    if (t2 < 0.0 && b >= 0.5 * v0) t2 = tprev + (0.5 * v0 - prev2) / (b - prev2) * (t - tprev);
    prev1 = a;
    prev2 = b;
    tprev = t;
  }
  return (x2 - x1) / (t2 - t1);
}

}  // namespace

TEST_CASE("critical time step matches the derived lattice values", "[solver]") {
  // docs/theory.md §3 (power iteration, derived independently): 0.557·Lc/c0 for a 4×4×4 block and
  // 0.542·Lc/c0 for a one-module plate at ν = 0.25.  Quoted to 3 digits: ±0.001 is their rounding
  // plus the convergence of our power iteration (relative 1e-8).
  const double lc = 5e-5;
  const LatticeModel block = build_cubic_lattice(test::box(4, 4, 4, lc), test::pmma());
  CHECK(critical_time_step(block.network, 0.0).time_step * kC0 / lc == Approx(0.557).margin(1e-3));
  const LatticeModel plate = build_cubic_lattice(test::box(40, 40, 1, lc), test::pmma());
  const CriticalStep cs = critical_time_step(plate.network, 0.0);
  CHECK(cs.time_step * kC0 / lc == Approx(0.542).margin(1e-3));
  // Mass-proportional damping shortens the step: Δt = (2/ω)(√(1+ξ²) − ξ).
  const double damping = 0.2 * cs.omega_max;
  const double xi = damping / (2.0 * cs.omega_max);
  CHECK(critical_time_step(plate.network, damping).time_step ==
        Approx(2.0 / cs.omega_max * (std::sqrt(1 + xi * xi) - xi)).epsilon(1e-6));
}

TEST_CASE("a time step above the critical one is refused", "[solver]") {
  const LatticeModel m = build_cubic_lattice(test::box(4, 4, 1), test::pmma());
  SolverSettings s;
  s.time_step = 1.01 * critical_time_step(m.network, 0.0).time_step;
  CHECK_THROWS_WITH(Simulation(m.network, s, {}, {}, {}, 1),
                    Catch::Contains("above the critical time step"));
}

TEST_CASE("a bar wave travels at sqrt(E/rho) along a slender bar", "[solver][wave][slow]") {
  // A 240-module bar of 3 × 3 modules: the front of a velocity step has wavelengths much longer
  // than the cross-section, where the lattice, uniaxially exact along its axes, gives √(E/ρ).
  // 2% is the tolerance; dispersion of the front and the lateral inertia (Rayleigh–Love
  // correction, ~ (ν·k·r)²) are well below it at this slenderness.
  const double lc = 5e-5;
  const LatticeModel m = build_cubic_lattice(test::box(240, 3, 3, lc), test::pmma());
  SolverSettings s;
  s.safety = 0.9;
  Simulation sim(m.network, s, {pull(m, "x_min", 0, 1.0, 0.0)}, {}, {}, 2);
  const double c = front_speed(sim, 1.0, 60 * lc, 180 * lc, lc);
  INFO("measured " << c << " m/s, sqrt(E/rho) = " << kC0 << " m/s");
  CHECK(c == Approx(kC0).epsilon(0.02));
}

TEST_CASE("a laterally constrained plane wave travels at sqrt(C11/rho)", "[solver][wave][slow]") {
  // Mirror planes on all four lateral faces (exact for the lattice's boundary weighting) make a
  // 2 × 2 module bar a slice of an infinite medium in uniaxial strain: c = √(C11/ρ) with
  // C11 = (2 + 8δ/9)·φ·E [docs/theory.md §1].  Tolerance 2% as above.
  for (double nu : {0.25, 0.35}) {
    const double lc = 5e-5;
    const LatticeSpec spec =
        with_mirrors(test::box(240, 2, 2, lc), {{1, 0}, {1, 1}, {2, 0}, {2, 1}});
    const LatticeModel m = build_cubic_lattice(spec, test::pmma(nu));
    SolverSettings s;
    std::vector<PrescribedMotion> bc = test::mirror_motions(m);
    bc.push_back(pull(m, "x_min", 0, 1.0, 0.0));
    Simulation sim(m.network, s, bc, {}, {}, 2);
    const double c11 = NayfehHefzy::from_poisson(nu).c11_factor() * kE;
    const double expected = std::sqrt(c11 / kRho);
    const double c = front_speed(sim, 1.0, 60 * lc, 180 * lc, lc);
    INFO("nu = " << nu << ": measured " << c << " m/s, sqrt(C11/rho) = " << expected);
    CHECK(c == Approx(expected).epsilon(0.02));
  }
}

TEST_CASE("undamped elastic vibration conserves energy over 10000 steps", "[solver][energy]") {
  // A free block with random small initial velocities (every mode excited, up to the highest):
  // T + U must stay constant.  With the ledger's T = ½ v_{n−1/2}·M·v_{n+1/2} the scheme conserves
  // it exactly for a linear network, so what remains is round-off and the (tiny, amplitude 1e-6
  // strain) geometric nonlinearity; the issue asks for drift < 1e-4.
  const LatticeModel m = build_cubic_lattice(test::box(6, 5, 4), test::pmma());
  SolverSettings s;
  s.safety = 0.95;
  Simulation sim(m.network, s, {}, {}, {}, 2);
  State st = sim.state();
  std::mt19937_64 rng(7);
  const double amp = 1e-6 * kC0;  // velocities giving strains ~1e-6
  for (std::size_t i = 0; i < st.vx.size(); ++i) {
    st.vx[i] = amp * (static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5);
    st.vy[i] = amp * (static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5);
    st.vz[i] = amp * (static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5);
  }
  sim.load_state(st);
  sim.measure();
  const double e0 = sim.last_ledger().kinetic + sim.last_ledger().elastic;
  double worst = 0.0;
  for (int n = 0; n < 10000; ++n) {
    REQUIRE(sim.step(n % 100 == 0));
    if (n % 100 == 0) {
      const EnergyLedger& e = sim.last_ledger();
      worst = std::max(worst, std::abs(e.kinetic + e.elastic - e0) / e0);
    }
  }
  INFO("largest relative energy change " << worst);
  CHECK(worst < 1e-4);
  WARN("undamped vibration: max |E - E0|/E0 over 10000 steps = " << worst);
}

TEST_CASE("damped vibration: the ledger books the damping work", "[solver][energy]") {
  // Same block, D_f such that most of the energy is damped away: T + U + D must stay E0.  The
  // ledger is exact for the scheme on a linear network, so the only error left is geometric
  // nonlinearity, of relative size ~ the strain amplitude.  The test checks both: the error is
  // below that size, and it grows in proportion to the amplitude (a bookkeeping error would not).
  const LatticeModel m = build_cubic_lattice(test::box(6, 5, 4), test::pmma());
  auto worst_error = [&](double amplitude) {
    SolverSettings s;
    s.damping = 2e6;  // 1/s: e-folding of the kinetic energy in ~0.5 µs, the run lasts ~40 µs
    Simulation sim(m.network, s, {}, {}, {}, 1);
    State st = sim.state();
    for (std::size_t i = 0; i < st.vx.size(); ++i) {
      st.vy[i] = amplitude * std::sin(3.0 * static_cast<double>(i));
    }
    sim.load_state(st);
    sim.measure();
    const double e0 = sim.last_ledger().kinetic + sim.last_ledger().elastic;
    double worst = 0.0;
    for (int n = 0; n < 3000; ++n) {
      REQUIRE(sim.step(true));
      const EnergyLedger& e = sim.last_ledger();
      worst = std::max(worst, std::abs(e.kinetic + e.elastic + e.damping - e0) / e0);
    }
    CHECK(sim.last_ledger().damping > 0.5 * e0);
    return worst;
  };
  const double amplitude = 1e-3;  // m/s: strains ~ v/c0 ≈ 6e-7
  const double small = worst_error(amplitude), large = worst_error(10 * amplitude);
  INFO("relative balance error " << small << " at 1e-3 m/s, " << large << " at 1e-2 m/s");
  CHECK(small < amplitude / kC0);
  // Proportional to the amplitude: ×10 within a factor 2 either way.
  CHECK(large / small > 5.0);
  CHECK(large / small < 20.0);
}

namespace {

// A notched plate pulled apart; returns the simulation after `end_time`.
struct PlateRun {
  LatticeModel model;
  std::unique_ptr<Simulation> sim;
  double worst_relative_error = 0.0;
  double max_work = 0.0;
};

PlateRun run_notched_plate(int threads, double end_time, int modules = 20) {
  PlateRun r;
  LatticeSpec spec = test::box(modules, modules, 1);
  spec.plane_strain = true;
  const double lc = spec.spacing;
  NotchSpec notch;
  notch.from = {0.0, modules / 2 * lc};
  notch.to = {modules / 4 * lc, modules / 2 * lc};
  spec.notches.push_back(notch);
  r.model = build_cubic_lattice(spec, test::pmma());
  SolverSettings s;
  s.fixed_component = {false, false, true};
  r.sim = std::make_unique<Simulation>(
      r.model.network, s,
      std::vector<PrescribedMotion>{pull(r.model, "y_max", 1, 5.0, 0.5e-6),
                                    pull(r.model, "y_min", 1, -5.0, 0.5e-6)},
      std::vector<AppliedForce>{}, std::vector<Probe>{}, threads);
  while (r.sim->state().time < end_time) {
    const bool rec = r.sim->state().step % 20 == 0;
    REQUIRE(r.sim->step(rec));
    if (rec) {
      r.worst_relative_error =
          std::max(r.worst_relative_error, r.sim->last_ledger().relative_balance_error());
    }
  }
  r.sim->measure();
  r.max_work = r.sim->last_ledger().max_external_work;
  return r;
}

// True when no path of intact (not broken) bars joins the top face to the bottom face.
bool separated(const LatticeModel& m, const Simulation& sim) {
  const Network& net = m.network;
  std::vector<std::vector<std::uint32_t>> adj(net.nodes.size());
  for (std::size_t b = 0; b < net.bars.size(); ++b) {
    if (sim.state().max_strain[b] >= net.bars.ultimate_strain[b]) continue;
    adj[net.bars.node_a[b]].push_back(net.bars.node_b[b]);
    adj[net.bars.node_b[b]].push_back(net.bars.node_a[b]);
  }
  std::vector<char> seen(net.nodes.size(), 0);
  std::queue<std::uint32_t> q;
  for (std::uint32_t n : m.node_sets.at("y_max")) {
    seen[n] = 1;
    q.push(n);
  }
  while (!q.empty()) {
    const std::uint32_t n = q.front();
    q.pop();
    for (std::uint32_t k : adj[n])
      if (!seen[k]) {
        seen[k] = 1;
        q.push(k);
      }
  }
  for (std::uint32_t n : m.node_sets.at("y_min"))
    if (seen[n]) return false;
  return true;
}

}  // namespace

TEST_CASE("energy closes through fracture to complete separation",
          "[solver][energy][fracture][slow]") {
  // 1 mm plate, 10 m/s opening: the nominal strain reaches ε_r = 0.06 in ~6 µs.  The ledger's
  // only error source is the trapezoidal work of bars on their nonlinear (softening) branch; the
  // issue's bound is 0.5% of the maximum external work at every output time.
  PlateRun r = run_notched_plate(2, 12e-6);
  const EnergyLedger& e = r.sim->last_ledger();
  INFO("W = " << e.external_work << " J, fracture " << e.fracture << " J, worst error "
              << r.worst_relative_error);
  CHECK(separated(r.model, *r.sim));
  CHECK(e.fracture > 0.0);
  CHECK(r.worst_relative_error < 0.005);
  WARN("notched plate to separation: max |balance error| = " << 100 * r.worst_relative_error
                                                             << "% of max external work");
}

TEST_CASE("results are bit-identical with 1 and 2 threads", "[solver][determinism]") {
  PlateRun one = run_notched_plate(1, 4e-6);
  PlateRun two = run_notched_plate(2, 4e-6);
  const State& a = one.sim->state();
  const State& b = two.sim->state();
  auto same = [](const std::vector<double>& u, const std::vector<double>& v) {
    return u.size() == v.size() && std::memcmp(u.data(), v.data(), u.size() * sizeof(double)) == 0;
  };
  CHECK(one.sim->broken_bar_count() > 0);
  CHECK(same(a.x, b.x));
  CHECK(same(a.vy, b.vy));
  CHECK(same(a.max_strain, b.max_strain));
  const EnergyLedger& la = one.sim->last_ledger();
  const EnergyLedger& lb = two.sim->last_ledger();
  CHECK(std::memcmp(&la, &lb, sizeof(EnergyLedger)) == 0);
}

TEST_CASE("a prismatic block pulled apart dissipates G_f per unit crack area",
          "[solver][fracture][slow]") {
  // A 6-module bar with mirror planes x_min, y_min, z_min (an octant of a bar twice as wide and
  // long), pulled slowly at x_max with light damping to keep it quasi-static.  The crack plane
  // must dissipate its G_f·A, A the modelled cross-section; 10% (the tolerance) covers the
  // bars next to it that soften a little and unload.
  //
  // A uniform bar softens everywhere at once; a real one cracks at its weakest section.  Here one
  // crack plane (bar midpoints in x ∈ [3, 3.5]·Lc: the x-edge bars 3→4, the centre bars 2.5→3.5
  // and the diagonals between) has half the toughness.  ε_p comes from the failure factor,
  // ε_p = R_f·√(G_f/((1−ν²)E)), so k_r ∝ G_f/ε_p² is the same everywhere, as in LDEM practice.
  // Measured while writing this test: a weak plane made by ε_p alone at fixed G_f does not
  // localise (its longer softening tail lets the diagonals re-harden it; every x-bar then breaks,
  // 2.7–5.5·G_f·A).  The grip at x_max is no mirror plane: its first module layer misses the
  // centre bar beyond the face and strains ~40% more than the interior, so the last module layers
  // are made tougher, as a specimen's grips are.  Why 6 modules: the bar must store less elastic
  // energy at the peak (½·E·ε_p²·L ≈ 25 J/m² per module of length) than the crack plane
  // dissipates (176 J/m²), or the rupture is a snap-back whose surplus overloads the bars next to
  // the crack (measured with 12 modules: 1.33–1.38·G_f·A).
  // Every registered law, with its defaults (constitutive/law_registry.hpp): each must spend its
  // G_f·A_f, whatever the shape of its softening.
  for (const LawInfo& law : law_registry())
    for (double lc : {5e-5, 2.5e-5}) {
      const int n = 3;
      const double gf = 352.3, weak_gf = 0.5 * gf;
      MaterialSpec mat = test::weak_plane_pmma(lc, gf, weak_gf);
      mat.law_settings = law.defaults;
      const LatticeModel m =
          build_cubic_lattice(with_mirrors(test::box(6, n, n, lc), {{0, 0}, {1, 0}, {2, 0}}), mat);
      const double length = 6 * lc;
      const double v = 0.02 * kC0 * 0.025;  // reaches ε_p·L in ~50 wave transits of the bar
      SolverSettings s;
      s.damping = 0.05 * kC0 / length;
      std::vector<PrescribedMotion> bc = test::mirror_motions(m);
      bc.push_back(pull(m, "x_max", 0, v, 5 * length / kC0));
      Simulation sim(m.network, s, bc, {}, {}, 2);
      // Well past ε_u of the whole bar (0.06 for the linear law, 0.105 for the exponential one).
      const double end = 3.0 * 0.06 * length / v;
      while (sim.state().time < end) REQUIRE(sim.step());
      sim.measure();
      const double area = n * n * lc * lc;
      const double total = sim.last_ledger().fracture;
      // What the bars of the weak crack plane dissipated (the law's own energy of each bar).
      double plane = 0.0;
      const Bars& bars = m.network.bars;
      visit_bar_law(bars.law_settings, [&](const auto& kernel) {
        for (std::size_t b = 0; b < bars.size(); ++b) {
          const double mx =
              0.5 * (m.network.nodes.x[bars.node_a[b]] + m.network.nodes.x[bars.node_b[b]]);
          if (mx > 2.95 * lc && mx < 3.55 * lc && bars.kind[b] != BarKind::mirror) {
            const auto bar =
                kernel.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
            plane += bar.dissipated_energy(BarHistory{sim.state().max_strain[b], 0.0},
                                           bars.rest_length[b]);
          }
        }
      });
      const double expected = weak_gf * area;
      INFO(law.name << ", Lc = " << lc << ": crack plane " << plane / expected << ", total "
                    << total / expected << " of G_f A = " << expected << " J");
      CHECK(plane == Approx(expected).epsilon(0.10));
      // The total also holds the bars of the corner-node plane x = 3Lc that the crack detaches from
      // the other side: the corner node is pulled by its weak x-edge bar and four weak diagonals
      // and held by one x-edge bar 2→3, which can break first (measured 1.14–1.21·G_f·A over
      // loading rates and damping, at both spacings).  At most those x-edge bars all break:
      // c_A·Lc²·G_f per module with G_f = 2·G_f,weak, i.e. 0.278·G_f,weak·A more.
      CHECK(total >= 0.95 * expected);
      CHECK(total <= (1.0 + 2.0 * fracture_area_coefficient()) * expected);
      WARN(law.name << ", Lc = " << lc << " m: crack-plane bars dissipate " << plane / expected
                    << " G_f A, all bars " << total / expected << " G_f A");
    }
}

TEST_CASE("gauge readings are taken at the time of the ledger", "[solver]") {
  // A face moved at a constant prescribed velocity v from t = 0: its mean displacement at the
  // recorded time t_n is exactly v·t_n (x_n = X + Σ Δt·v_{k+1/2}, k < n), not v·t_{n+1}.
  const LatticeModel m = build_cubic_lattice(test::box(4, 4, 4), test::pmma());
  const double v = 2.0;
  Simulation sim(m.network, SolverSettings{}, {pull(m, "x_max", 0, v, 0.0)}, {}, {}, 1);
  for (int n = 0; n < 50; ++n) REQUIRE(sim.step(n == 37));
  const Reading& r = sim.last_reading();
  CHECK(r.time == Approx(37 * sim.dt()).epsilon(1e-12));
  // Sum of 37 identical increments: relative round-off ~1e-15.
  CHECK(r.displacement[0] == Approx(v * r.time).epsilon(1e-12));
  CHECK(sim.last_ledger().time == r.time);
}
