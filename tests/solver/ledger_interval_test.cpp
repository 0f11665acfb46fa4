// The energy ledger does not depend on how often it is recorded (solver/energy_ledger.hpp):
// a lattice pulled to fracture, a bonded-particle disc squeezed between platens and an
// impactor on a bonded cylinder, each recorded every step, every 2 and 7 steps and at its case's
// interval, give the same rows at common steps, the same final ledger and a small balance error;
// a platen closing on a particle at rest books exactly the energy the contact stores (the
// one-step error of the trapezoidal wall work that made the first contact row's error, and with
// it the largest relative error and the runaway test, depend on the recording interval); the
// runaway test is relative to the energy in play and ignores round-off.
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "driver/model.hpp"
#include "io/case_spec.hpp"
#include "particles/packing.hpp"
#include "particles/particle_model.hpp"
#include "solver/energy_ledger.hpp"
#include "solver/simulation.hpp"

using namespace ldem;

namespace {

// Every term of a ledger row (and its balance), for comparing rows term by term.
constexpr int kTerms = 17;
std::array<double, kTerms> terms(const EnergyLedger& e) {
  return {e.time,
          e.external_work,
          e.kinetic,
          e.elastic,
          e.damping,
          e.fracture,
          e.fracture_law,
          e.max_external_work,
          e.rotational_kinetic,
          e.elastic_shear,
          e.elastic_bending,
          e.elastic_twist,
          e.contact_elastic,
          e.rotational_damping,
          e.friction,
          e.fracture_modes,
          e.balance_error()};
}
const char* const kTermNames[kTerms] = {"time",
                                        "external_work",
                                        "kinetic",
                                        "elastic",
                                        "damping",
                                        "fracture",
                                        "fracture_law",
                                        "max_work",
                                        "rotational_kinetic",
                                        "elastic_shear",
                                        "elastic_bending",
                                        "elastic_twist",
                                        "contact_elastic",
                                        "rotational_damping",
                                        "friction",
                                        "fracture_modes",
                                        "balance_error"};

// One run as driver/run.cpp schedules it: step n records the ledger at t_n when n % every == 0,
// and the end is measured at t_N.
struct Recorded {
  std::vector<std::int64_t> steps;
  std::vector<EnergyLedger> rows;
  EnergyLedger final_row;
  double max_relative_error = 0.0;  // over the recorded rows, as the run's summary
  bool runaway = false;             // Simulation::energy_runaway at any recorded row
};

Recorded run(const Model& model, std::int64_t total, std::int64_t every) {
  const auto sim = make_simulation(model, 1);
  Recorded r;
  for (std::int64_t n = 0; n < total; ++n) {
    const bool rec = n % every == 0;
    REQUIRE(sim->step(rec));
    if (!rec) continue;
    r.steps.push_back(n);
    r.rows.push_back(sim->last_ledger());
    r.max_relative_error =
        std::max(r.max_relative_error, sim->last_ledger().relative_balance_error());
    r.runaway = r.runaway || sim->energy_runaway();
  }
  sim->measure();
  r.final_row = sim->last_ledger();
  r.max_relative_error = std::max(r.max_relative_error, r.final_row.relative_balance_error());
  return r;
}

// `case_file` (from the source tree) with `overrides`, recorded every step, every 2 and 7 steps
// and at the case's own interval (as driver/run.cpp: output.energy_interval / Δt rounded, or 200
// rows per run).  Checks the rows against the every-step run and returns the every-step run.
Recorded check_intervals(const std::string& case_file, const std::vector<std::string>& overrides,
                         double max_balance) {
  const CaseSpec spec =
      parse_case_file(std::filesystem::path(LDEM_SOURCE_DIR) / case_file, overrides);
  const Model model = build_model(spec);
  const double dt = make_simulation(model, 1)->dt();
  const std::int64_t total = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::ceil(spec.solver.end_time / dt - 1e-9)));
  const std::int64_t by_case =
      spec.output.energy_interval > 0.0
          ? std::max<std::int64_t>(1, std::llround(spec.output.energy_interval / dt))
          : std::max<std::int64_t>(1, total / 200);
  const Recorded every_step = run(model, total, 1);
  const double max_work = every_step.final_row.max_external_work;
  REQUIRE(max_work > 0.0);
  std::printf("%s: %lld steps, max W %.4g J, final balance %.3g of max W\n", case_file.c_str(),
              static_cast<long long>(total), max_work,
              every_step.final_row.balance_error() / max_work);
  for (const std::int64_t every : {std::int64_t{1}, std::int64_t{2}, std::int64_t{7}, by_case}) {
    const Recorded r = every == 1 ? every_step : run(model, total, every);
    INFO(case_file << " recorded every " << every << " steps");
    std::printf("  every %3lld steps: %5zu rows, max |balance error| %.4g of max W so far%s\n",
                static_cast<long long>(every), r.rows.size(), r.max_relative_error,
                r.runaway ? ", RUNAWAY" : "");
    // The same state gives the same sums in the same order, so the rows should agree to the
    // bit; 1e-12 of max W leaves room for a summation order (1e4 ulps of the largest energy)
    // and is 9 orders below the first-contact error of the trapezoidal wall work.
    const double tol = 1e-12 * max_work;
    double worst = 0.0;
    int worst_term = 0;
    for (std::size_t k = 0; k < r.rows.size(); ++k) {
      REQUIRE(r.steps[k] % every == 0);
      const auto a = terms(r.rows[k]), b = terms(every_step.rows[r.steps[k]]);
      for (int q = 1; q < kTerms; ++q) {
        if (std::abs(a[q] - b[q]) > worst) {
          worst = std::abs(a[q] - b[q]);
          worst_term = q;
        }
      }
      CHECK(a[0] == b[0]);
    }
    INFO("largest difference " << worst << " J in " << kTermNames[worst_term]);
    CHECK(worst <= tol);
    const auto fa = terms(r.final_row), fb = terms(every_step.final_row);
    for (int q = 0; q < kTerms; ++q) {
      INFO("final " << kTermNames[q]);
      CHECK(std::abs(fa[q] - fb[q]) <= tol);
    }
    // Small at every recorded row, relative to the work done so far, whatever the interval.
    CHECK(r.max_relative_error < max_balance);
    CHECK_FALSE(r.runaway);
  }
  return every_step;
}

}  // namespace

TEST_CASE("a platen closing on a particle at rest books the energy the contact stores",
          "[solver][particles][ledger]") {
  // One sphere (r = 1 mm) at rest under a wall advancing a = u·Δt per step along −y, placed so
  // that the contact closes at 3/4 of a step: δ_n = a/4 at the first contact step.  The wall's
  // work of that step is then exactly the contact's stored energy E_n(δ_n); the trapezoid
  // ½F_n·a booked 2·E_n (linear) or 5/2·E_n (Hertz) for it.  Then, while they touch, the
  // linear law keeps the balance closed to round-off (central differences on a linear force),
  // for 50 steps (the contact lasts about half a period, 100 steps).
  const double r = 1e-3, u = 0.5;
  for (const auto normal : {ContactLaw::Normal::linear, ContactLaw::Normal::hertz}) {
    const bool hertz = normal == ContactLaw::Normal::hertz;
    INFO((hertz ? "Hertz" : "linear"));
    Packing p;
    p.dimension = 3;
    p.add(0.0, 0.0, 0.0, r);
    ParticleMaterial mat;
    mat.density = 2500.0;
    mat.bond.young_modulus = 30e9;
    mat.bond.poisson_ratio = 0.2;
    mat.bond.tensile_strength = 10e6;
    mat.bond.fracture_energy = 50.0;
    const ParticleModel pm = build_particle_model(p, mat);
    ContactLaw law;
    law.normal_model = normal;
    law.normal_stiffness = 1e6;  // linear: k_n [N/m]
    law.tangential_stiffness = 1e6;
    law.friction_coefficient = 0.3;
    BondedParticleSpec rot = bonded_particle_spec(pm, law);
    // Hertz against a rigid wall: K = (4/3)·E/(1 − ν²)·√r = 9.5e5 N/m^{3/2} for E = 2.25e7 Pa.
    rot.contact_young_modulus = 2.25e7;
    rot.contact_poisson_ratio = 0.0;
    const double stiffness = hertz ? 4.0 / 3.0 * 2.25e7 * std::sqrt(r) : 1e6;
    SolverSettings settings;
    settings.time_step = 1e-7;  // 1/200 of the contact's period, 2π·√(m/k) = 2.0e-5 s
    const double dt = settings.time_step, a = u * dt;
    const int first_contact = 10;  // the step whose t_n = 10·Δt sees the first overlap
    RigidWall wall;
    wall.name = "platen";
    wall.normal = {0.0, -1.0, 0.0};
    wall.velocity = {0.0, -u, 0.0};
    wall.point = {0.0, r + (first_contact - 0.25) * a, 0.0};
    rot.walls.push_back(wall);
    Simulation sim(pm.network, settings, {}, {}, {}, 1,
                   std::make_unique<BondedParticleForces>(pm.network, rot));
    double worst_in_contact = 0.0;
    for (int n = 0; n <= first_contact + 50; ++n) {
      REQUIRE(sim.step(true));
      const EnergyLedger& e = sim.last_ledger();
      if (n < first_contact) {
        CHECK(e.external_work == 0.0);
        continue;
      }
      REQUIRE(e.contact_elastic > 0.0);
      if (n == first_contact) {
        // δ_n = a/4 up to the round-off of the wall position (1e-16 of r, i.e. 4e-9 of δ_n).
        const double overlap = hertz ? std::pow(e.contact_elastic / (0.4 * stiffness), 0.4)
                                     : std::sqrt(2.0 * e.contact_elastic / stiffness);
        CHECK(overlap == Approx(0.25 * a).epsilon(1e-6));
        std::printf("%s platen, first contact step: W = %.6e J, stored %.6e J\n",
                    hertz ? "Hertz" : "linear", e.external_work, e.contact_elastic);
        // Round-off of the overlap (a few ulps of r over an overlap of 1.25e-8 m): 1e-6.
        CHECK(e.external_work == Approx(e.contact_elastic).epsilon(1e-6));
        CHECK(e.relative_balance_error() < 1e-6);
        CHECK_FALSE(sim.energy_runaway());
      } else if (!hertz) {
        worst_in_contact = std::max(worst_in_contact, e.relative_balance_error());
      }
    }
    if (!hertz) {
      std::printf("linear platen: worst |balance| %.3g of W over 50 steps in contact\n",
                  worst_in_contact);
      CHECK(worst_in_contact < 1e-6);
    }
  }
}

TEST_CASE("the runaway test is relative to the energy in play and ignores round-off",
          "[solver][ledger]") {
  const double floor = 1e-14;  // 1e-12 of a peak bond energy of 1e-2 J
  EnergyLedger noise;  // a packing at rest: bond energies of round-off, a reversing velocity
  noise.kinetic = -1e-19;
  noise.elastic = 3e-26;
  CHECK(std::abs(noise.balance_error()) > 0.5 * noise.energy_scale());
  CHECK_FALSE(noise.runaway(floor));
  EnergyLedger stable;  // 1 J worked in, 0.1 % of it unaccounted
  stable.external_work = stable.max_external_work = 1.0;
  stable.kinetic = 0.3;
  stable.elastic = 0.6;
  stable.contact_elastic = 0.099;
  CHECK_FALSE(stable.runaway(floor));
  EnergyLedger unstable = stable;  // a runaway: the state holds 85 J that no work supplied
  unstable.kinetic = 40.0;
  unstable.elastic = 45.0;
  CHECK(unstable.energy_scale() > 85.0);
  CHECK(unstable.runaway(floor));
  // Energy that no work supplied, held by particle terms only, counts as much as K and U.
  EnergyLedger spinning = stable;
  spinning.rotational_kinetic = 10.0;
  CHECK(spinning.runaway(floor));
}

TEST_CASE("the ledger of a lattice pulled to fracture does not depend on the recording interval",
          "[solver][ledger]") {
  // cases/04: a 6 × 3 × 3 octant with symmetry planes and a prescribed grip velocity, through
  // fracture.  The lattice's standard: 0.0624 % of max W (README); 1e-3 bounds it.
  const Recorded r = check_intervals("cases/04_block_fracture/case.toml", {}, 1e-3);
  CHECK(r.final_row.fracture_law > 0.0);
}

TEST_CASE("the ledger of a particle disc between platens does not depend on the recording interval",
          "[solver][particles][ledger]") {
  // cases/07 up to 3e-5 s: the platens touch the disc at step 383 (7.0e-6 s) and load it to
  // ~2e-3 J.  Recorded every step, the first contact row had a balance error of 0.52 of the work
  // so far (and tripped the runaway test), every 2 steps 0.10, at the case's interval 0.0038.
  // The bound on the particle ledger is 1 % of max W (brazilian_case_test).
  check_intervals("cases/07_brazilian_particles/case.toml", {"solver.end_time=3e-5"}, 1e-2);
}

TEST_CASE(
    "the ledger of an impactor on a bonded cylinder does not depend on the recording interval",
    "[solver][particles][ledger]") {
  // validation/impact_breakage/silc.toml up to 5e-5 s: the ball touches the cylinder after ~25
  // steps and crushes its top.  The SILC ledger is within 0.25 % of the launch energy (README).
  check_intervals("validation/impact_breakage/silc.toml", {"solver.end_time=5e-5"}, 2.5e-3);
}

TEST_CASE("the ledger of cases/07 through splitting does not depend on the recording interval",
          "[solver][particles][ledger][slow]") {
  // The whole case (9831 steps, 165 bonds broken): 0.118 % of max W at every interval.
  const Recorded r = check_intervals("cases/07_brazilian_particles/case.toml", {}, 2e-3);
  CHECK(r.final_row.fracture_law > 0.0);
}
