// Compressive failure of the bars (RochaBilinear with ε_pc = −c·ε_p, crushing energy g·W_t) in
// the two solvers: the energy ledger closes through crushing, and the results do not depend on
// the thread count.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "../../solver/quasi_static.hpp"
#include "../../solver/simulation.hpp"
#include "../test_models.hpp"

using namespace ldem;

namespace {

// A PMMA-like plate (plane strain, modules × modules of 50 µm) whose bars crush at c× their
// tensile peak strain, k_r = 3 in tension and in compression.
LatticeModel crushable_plate(double c, int modules = 10) {
  LatticeSpec spec = test::box(modules, modules, 1);
  spec.plane_strain = true;
  MaterialSpec mat = test::pmma();
  mat.ultimate_ratio = FieldSpec::constant_value(3.0);  // k_r = 3
  // g = c²: ε_rc/ε_pc = k_r, the tension's shape
  mat.law_settings = RochaBilinearLaw::Settings{1.0, 0.0, c, c * c};
  return build_cubic_lattice(spec, mat);
}

PrescribedMotion motion(const LatticeModel& m, const std::string& face, int comp, double value,
                        PrescribedMotion::Kind kind, double ramp = 0.0) {
  PrescribedMotion pm;
  pm.name = face;
  pm.nodes = m.node_sets.at(face);
  pm.component = comp;
  pm.kind = kind;
  pm.value = value;
  pm.ramp_time = ramp;
  return pm;
}

struct Crushed {
  std::unique_ptr<Simulation> sim;
  double worst = 0.0;
};

// Platens closing at 2 × 5 m/s (ramped over 0.5 µs): on the 6-module plate (0.3 mm) the nominal
// strain reaches ε_pc = −0.025 in ~1 µs, −0.15 at the end (5 µs).
Crushed crush_explicit(const LatticeModel& m, int threads, double end_time) {
  SolverSettings s;
  s.fixed_component = {false, false, true};
  s.damping = 2e5;  // 1/s: damps the platen waves a little, booked by the ledger
  Crushed r;
  r.sim = std::make_unique<Simulation>(
      m.network, s,
      std::vector<PrescribedMotion>{
          motion(m, "y_max", 1, -5.0, PrescribedMotion::Kind::velocity, 0.5e-6),
          motion(m, "y_min", 1, 5.0, PrescribedMotion::Kind::velocity, 0.5e-6)},
      std::vector<AppliedForce>{}, std::vector<Probe>{}, threads);
  while (r.sim->state().time < end_time) {
    const bool rec = r.sim->state().step % 10 == 0;
    REQUIRE(r.sim->step(rec));
    if (rec) r.worst = std::max(r.worst, r.sim->last_ledger().relative_balance_error());
  }
  r.sim->measure();
  return r;
}

}  // namespace

TEST_CASE("explicit: the ledger closes through crushing", "[solver][compression][energy]") {
  const LatticeModel m = crushable_plate(1.0, 6);
  Crushed one = crush_explicit(m, 1, 5e-6);
  const EnergyLedger& e = one.sim->last_ledger();
  const auto& mins = one.sim->state().min_strain;
  INFO("most compressive strain " << *std::min_element(mins.begin(), mins.end()) << ", eps_pc "
                                  << m.network.bars.law(0).compressive_peak_strain);
  INFO("crushed " << one.sim->crushed_bar_count() << " broken " << one.sim->broken_bar_count()
                  << ", W = " << e.external_work << " J, fracture (law) " << e.fracture_law
                  << " J, worst balance error " << one.worst);
  CHECK(one.sim->crushed_bar_count() > 0);
  CHECK(e.fracture_law > 0.0);
  // The bound for the explicit ledger: 0.5 % of the maximum external work.
  CHECK(one.worst < 0.005);
  WARN("explicit crushing: max |balance error| " << 100 * one.worst << " % of max external work, "
                                                 << one.sim->crushed_bar_count()
                                                 << " bars crushed");
}

TEST_CASE("explicit crushing is bit-identical with 1 and 2 threads",
          "[solver][compression][determinism][slow]") {
  const LatticeModel m = crushable_plate(1.0, 6);
  Crushed one = crush_explicit(m, 1, 5e-6);
  Crushed two = crush_explicit(m, 2, 5e-6);
  const auto same = [](const std::vector<double>& u, const std::vector<double>& v) {
    return u.size() == v.size() && std::memcmp(u.data(), v.data(), u.size() * sizeof(double)) == 0;
  };
  CHECK(two.sim->crushed_bar_count() > 0);
  CHECK(same(one.sim->state().min_strain, two.sim->state().min_strain));
  CHECK(same(one.sim->state().x, two.sim->state().x));
  const EnergyLedger& la = one.sim->last_ledger();
  const EnergyLedger& lb = two.sim->last_ledger();
  CHECK(std::memcmp(&la, &lb, sizeof(EnergyLedger)) == 0);
}

namespace {
// The plate of the test below crushed under platen displacement control in `steps` increments:
// the peak and last load, the crushed bars, the ledger at the end, and the largest shortfall of
// W − U below the law's dissipation over the increments, relative to the law's dissipation then.
struct CrushRun {
  double peak = 0.0, last = 0.0, worst_shortfall = 0.0;
  std::size_t crushed = 0;
  EnergyLedger ledger;
};
CrushRun crush_quasi_statically(int steps) {
  const LatticeModel m = crushable_plate(1.5);
  const double height = 10 * 5e-5;
  std::vector<PrescribedMotion> bc = {
      motion(m, "y_min", 1, 0.0, PrescribedMotion::Kind::displacement),
      motion(m, "y_max", 1, -1.0, PrescribedMotion::Kind::displacement)};
  PrescribedMotion pin = motion(m, "y_min", 0, 0.0, PrescribedMotion::Kind::displacement);
  pin.nodes = {m.node_sets.at("y_min").front()};
  bc.push_back(pin);
  PrescribedMotion flat = pin;  // plane strain: z fixed everywhere
  flat.component = 2;
  flat.nodes.clear();
  for (std::uint32_t i = 0; i < m.network.nodes.size(); ++i) flat.nodes.push_back(i);
  bc.push_back(flat);
  QuasiStaticSettings s;
  s.steps = steps;
  s.control_nodes = m.node_sets.at("y_max");
  s.control_component = 1;
  s.final_control = -0.075 * height;  // twice the bars' ε_pc = −0.0375
  QuasiStaticSolver qs(m.network, s, bc, {}, {});
  CrushRun out;
  while (!qs.finished()) {
    qs.advance();
    out.peak = std::max(out.peak, -qs.reading().reaction[1]);
    const EnergyLedger& e = qs.ledger();
    if (e.fracture_law > 0.0) {
      out.worst_shortfall =
          std::max(out.worst_shortfall, (e.fracture_law - e.fracture) / e.fracture_law);
    }
  }
  out.last = -qs.reading().reaction[1];
  out.crushed = qs.crushed_bar_count();
  out.ledger = qs.ledger();
  return out;
}
}  // namespace

TEST_CASE("quasi-static: compression past the peak, the law's dissipation within W − U",
          "[solver][compression][quasi_static]") {
  // Platen displacement control (y_max down, y_min fixed, one node pinned in x).  The bars'
  // dissipation is exact (their histories); W is summed by trapezoids over the increments, which
  // on the concave pre-peak branch under-count it, so W − U may fall short of the law's
  // dissipation by a discretisation error, and by nothing else: the shortfall must vanish as the
  // increments shrink.  Measured when written: 1.47 / 0.88 / 0.74 / 0.25 % at 75 / 150 / 300 /
  // 600 increments.  Over a 4× refinement a first-order error falls to 0.25 of itself; 0.5 is
  // asked, halfway to no convergence at all, because crushing events that fall inside an
  // increment make the error only piecewise smooth.  W − U also exceeds the law by the elastic
  // energy released when the load drops within an increment (displacement control cannot follow
  // a snap-back): that part does not vanish and is not tested here.
  const CrushRun coarse = crush_quasi_statically(150);
  const CrushRun fine = crush_quasi_statically(600);
  INFO("worst shortfall of W - U below the law: " << coarse.worst_shortfall << " (150 steps), "
                                                  << fine.worst_shortfall << " (600 steps)");
  CHECK(coarse.worst_shortfall > 0.0);  // else the refinement below would test nothing
  CHECK(fine.worst_shortfall < 0.5 * coarse.worst_shortfall);
  INFO("peak " << coarse.peak << " N, last " << coarse.last << " N, crushed " << coarse.crushed);
  CHECK(coarse.crushed > 0);
  CHECK(coarse.ledger.fracture_law > 0.0);
  CHECK(coarse.last < 0.5 * coarse.peak);  // a peak, then the load falls
  WARN("quasi-static crushing, 150 steps: W - U = "
       << coarse.ledger.fracture / coarse.ledger.fracture_law << " x the law's dissipation, "
       << coarse.crushed << " bars crushed; worst shortfall " << coarse.worst_shortfall
       << ", at 600 steps " << fine.worst_shortfall);
}
