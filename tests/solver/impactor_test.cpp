// The sphere impactor (particles/bonded_particle_forces.hpp SphereImpactor,
// particles/impactor.hpp): a Hertz impact on one free particle against the closed form (peak force,
// contact duration), and the ledger and momentum of an impact on a bonded cluster that does not
// break.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "particles/impactor.hpp"
#include "particles/packing.hpp"
#include "particles/particle_model.hpp"
#include "solver/simulation.hpp"

using namespace ldem;

namespace {

ParticleMaterial strong_rock() {
  ParticleMaterial m;
  m.density = 2650.0;
  m.bond.young_modulus = 60e9;
  m.bond.poisson_ratio = 0.25;
  m.bond.radius_factor = 1.0;
  m.bond.tensile_strength = 5e9;  // far above what the impacts below load: nothing breaks
  m.bond.fracture_energy = 1e6;
  return m;
}

ContactLaw hertz_contact(double kt) {
  ContactLaw c;
  c.normal_model = ContactLaw::Normal::hertz;
  c.tangential_stiffness = kt;
  c.friction_coefficient = 0.0;
  return c;
}

// ∫_0^1 dx / √(1 − x^{5/2}) by the substitution x = 1 − u², midpoint rule (the integrand's
// endpoint singularity becomes smooth): 1.4716 (Johnson, Contact Mechanics §11.4).
double hertz_duration_integral() {
  const int n = 200000;
  double sum = 0.0;
  for (int k = 0; k < n; ++k) {
    const double u = (k + 0.5) / n;
    const double x = 1.0 - u * u;
    sum += 2.0 * u / std::sqrt(1.0 - std::pow(x, 2.5));
  }
  return sum / n;
}

}  // namespace

TEST_CASE("a sphere impactor on one free particle follows Hertz's closed form",
          "[solver][particles][impactor]") {
  // The SILC ball (R = 25.44 mm, E = 360 GPa, ν = 0.3, steel 7850 kg/m³; Oladele et al. 2021 Table
  // 1) at 2 m/s on a free 1 mm particle (E = 60 GPa, ν = 0.25), head-on along −z.
  const double r = 1e-3, big_r = 25.44e-3, v0 = 2.0;
  Packing p;
  p.dimension = 3;
  p.add(0.0, 0.0, 0.0, r);
  ParticleModel pm = build_particle_model(p, strong_rock());
  BondedParticleSpec rot = bonded_particle_spec(pm, hertz_contact(0.0));
  rot.contact_young_modulus = 60e9;
  rot.contact_poisson_ratio = 0.25;
  ImpactorSpec is;
  is.radius = big_r;
  is.density = 7850.0;
  is.young_modulus = 360e9;
  is.poisson_ratio = 0.3;
  is.centre = {0.0, 0.0, r + big_r + 1e-6};
  is.velocity = {0.0, 0.0, -v0};
  add_sphere_impactor(pm, rot, is);
  const double m = pm.network.nodes.mass[0], big_m = pm.network.nodes.mass[1];
  // Closed form (Johnson eqs. 11.23–11.25): m* = mM/(m+M), 1/E* = Σ(1−ν²)/E, R* = rR/(r+R),
  // δ_max = (15 m* v² / (16 E* √R*))^{2/5}, F_max = (4/3) E* √R* δ_max^{3/2},
  // t_c = 2·(δ_max/v)·∫_0^1 (1 − x^{5/2})^{−1/2} dx.
  const double m_red = m * big_m / (m + big_m);
  const double e_star = 1.0 / ((1.0 - 0.0625) / 60e9 + (1.0 - 0.09) / 360e9);
  const double r_star = r * big_r / (r + big_r);
  const double delta = std::pow(15.0 * m_red * v0 * v0 / (16.0 * e_star * std::sqrt(r_star)), 0.4);
  const double f_max = 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(delta, 1.5);
  const double t_c = 2.0 * delta / v0 * hertz_duration_integral();

  SolverSettings settings;
  settings.time_step = t_c / 1000.0;
  Simulation sim(pm.network, settings, {}, {}, {}, 1,
                 std::make_unique<BondedParticleForces>(pm.network, rot));
  REQUIRE(settings.time_step <= sim.critical_time_step());
  const int steps = static_cast<int>((1e-6 / v0 + 1.5 * t_c) / sim.dt());
  double peak = 0.0, first = -1.0, last = -1.0, worst = 0.0;
  for (int k = 0; k < steps; ++k) {
    REQUIRE(sim.step(true));
    const double f = sim.last_reading().wall_force.at(0);
    if (f > 0.0) {
      if (first < 0.0) first = sim.last_reading().time;
      last = sim.last_reading().time;
    }
    peak = std::max(peak, f);
    worst = std::max(worst, sim.last_ledger().relative_balance_error());
  }
  // Contact over (first − dt, last + dt): the duration is last − first + dt to ±dt.
  const double duration = last - first + sim.dt();
  std::printf(
      "Hertz impact, ball on one particle (1000 steps per contact): F_max %.6g N vs %.6g N "
      "(%+.2e), t_c %.6g s vs %.6g s (%+.2e), worst |balance| %.2e of T_0\n",
      peak, f_max, peak / f_max - 1.0, duration, t_c, duration / t_c - 1.0, worst);
  // Peak: the force is sampled every step; near the peak F is flat to O((π·dt/t_c)²) ~ 1e-5,
  // and central differences on the Hertz spring err O((ω dt)²) ~ 1e-5: 1e-3 bounds both.
  CHECK(peak == Approx(f_max).epsilon(1e-3));
  // Duration: resolved to one step at each end, 2 dt = 2e-3 t_c.
  CHECK(duration == Approx(t_c).epsilon(2.5e-3));
  CHECK(worst < 1e-4);
  // The particle leaves at (2M/(m+M))·v0 (elastic, head-on).
  CHECK(-sim.state().vz[0] == Approx(2.0 * big_m / (m + big_m) * v0).epsilon(1e-4));
}

TEST_CASE("an impactor on a bonded cluster keeps the ledger and the momentum",
          "[solver][particles][impactor]") {
  // Unbreakable bonded cluster (R 0.5–1 mm, 4 mm cube), free in space; the ball falls on it
  // at 3 m/s; Hertz contacts, no friction and no damping.  The launch energy is the only
  // input: the ledger must close against it and momentum stays M·v0.
  const Region region = box_region({0.0, 0.0, 0.0}, {4e-3, 4e-3, 4e-3});
  PackingSpec spec;
  spec.min_radius = 0.5e-3;
  spec.max_radius = 1e-3;
  spec.seed = 5;
  ParticleModel pm = build_particle_model(generate_packing(region, spec), strong_rock());
  REQUIRE(pm.network.bars.size() > 20);
  BondedParticleSpec rot = bonded_particle_spec(pm, hertz_contact(1e5));
  rot.contact_young_modulus = 60e9;
  rot.contact_poisson_ratio = 0.25;
  double top = 0.0;
  for (std::size_t i = 0; i < pm.network.nodes.size(); ++i) {
    top = std::max(top, pm.network.nodes.z[i] + pm.radius[i]);
  }
  ImpactorSpec is;
  is.radius = 5e-3;
  is.density = 7850.0;
  is.young_modulus = 360e9;
  is.centre = {2e-3, 2e-3, top + 5e-3 + 1e-6};
  is.velocity = {0.0, 0.0, -3.0};
  add_sphere_impactor(pm, rot, is);
  SolverSettings settings;
  Simulation sim(pm.network, settings, {}, {}, {}, 1,
                 std::make_unique<BondedParticleForces>(pm.network, rot));
  const double launch = 0.5 * pm.network.nodes.mass.back() * 9.0;
  double worst = 0.0, peak = 0.0;
  const int steps = 6000;
  for (int k = 0; k < steps; ++k) {
    REQUIRE(sim.step(true));
    worst = std::max(worst, sim.last_ledger().relative_balance_error());
    peak = std::max(peak, sim.last_reading().wall_force.at(0));
  }
  const State& s = sim.state();
  double pz = 0.0, px = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < s.vz.size(); ++i) {
    const double mi = pm.network.nodes.mass[i];
    pz += mi * s.vz[i];
    px += mi * s.vx[i];
    scale += mi * std::abs(s.vz[i]);
  }
  const double p0 = -3.0 * pm.network.nodes.mass.back();
  std::printf(
      "impactor on a bonded cluster (%zu spheres, %zu bonds, %d steps of %.3g s): peak force "
      "%.4g N, worst |balance| %.2e of the launch energy %.4g J, momentum drift %.2e\n",
      pm.network.nodes.size() - 1, pm.network.bars.size(), steps, sim.dt(), peak, worst, launch,
      std::abs(pz - p0) / std::abs(p0));
  CHECK(peak > 0.0);                   // it did hit
  CHECK(sim.broken_bar_count() == 0);  // and broke nothing (an elastic test)
  // Ledger: the contacts are nonlinear (Hertz) and the bonds rotate; the existing particle
  // tests close to ~1e-5 of T_0 at their resolution: 1e-3 leaves margin, far below the 1%
  // the laboratory requires.
  CHECK(worst < 1e-3);
  // Momentum: forces are pairwise equal and opposite, so Σ m v changes only by round-off.
  CHECK(std::abs(pz - p0) < 1e-12 * scale);
  CHECK(std::abs(px) < 1e-12 * scale);
}
