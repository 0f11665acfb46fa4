// Rotations, bond modes and contacts in the one integrator (particles/bonded_particle_forces.hpp):
// an isolated bonded cluster conserves momentum, angular momentum and energy; a rigid rotation
// loads nothing; 1 and 2 threads agree to the bit; two-particle impacts through the solver
// conserve energy (elastic) or lose what Coulomb sliding predicts (frictional).
#include "particles/bonded_particle_forces.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>

#include "io/checkpoint.hpp"
#include "particles/packing.hpp"
#include "particles/particle_model.hpp"
#include "solver/rotation.hpp"
#include "solver/simulation.hpp"

using namespace ldem;

namespace {

ParticleMaterial rock() {
  ParticleMaterial m;
  m.density = 2500.0;
  m.bond.young_modulus = 30e9;
  m.bond.poisson_ratio = 0.2;
  m.bond.radius_factor = 0.8;
  m.bond.tensile_strength = 10e6;
  m.bond.fracture_energy = 50.0;
  return m;
}

ContactLaw linear_contact(double k, double mu) {
  ContactLaw c;
  c.normal_stiffness = k;
  c.tangential_stiffness = k;
  c.friction_coefficient = mu;
  return c;
}

// Uniform in [−1, 1) from our own 53-bit conversion (deterministic on every platform).
struct Uniform {
  std::mt19937_64 gen;
  explicit Uniform(std::uint64_t seed) : gen(seed) {}
  double operator()() { return 2.0 * static_cast<double>(gen() >> 11) * 0x1.0p-53 - 1.0; }
};

// A 3D bonded cluster of spheres (R 0.5–1 mm) in a 5 mm cube placed 10–30 mm from the origin,
// so that x × v matters in the angular momentum.
struct Cluster {
  ParticleModel model;
  BondedParticleSpec rot;
};
Cluster bonded_cluster() {
  const Region region = box_region({10e-3, 20e-3, 30e-3}, {15e-3, 25e-3, 35e-3});
  PackingSpec spec;
  spec.min_radius = 0.5e-3;
  spec.max_radius = 1e-3;
  spec.seed = 7;
  Cluster c{build_particle_model(generate_packing(region, spec), rock()), {}};
  // Contact stiffness of the order of a bond's normal stiffness E·A_b/L.
  c.rot = bonded_particle_spec(c.model, linear_contact(1e7, 0.3));
  return c;
}

// Random velocities (≈ 5 mm/s, strains ~ v/c ≈ 1e-6, far below ε_p = 3.3e-4) and spins.
void shake(Simulation& sim, std::uint64_t seed) {
  State s = sim.state();
  Uniform u(seed);
  for (std::size_t i = 0; i < s.vx.size(); ++i) {
    s.vx[i] = 5e-3 * u();
    s.vy[i] = 5e-3 * u();
    s.vz[i] = 5e-3 * u();
    s.wx[i] = 5.0 * u();
    s.wy[i] = 5.0 * u();
    s.wz[i] = 5.0 * u();
  }
  sim.load_state(std::move(s));
}

struct Momenta {
  std::array<double, 3> linear{}, angular{};
  double linear_scale = 0.0, angular_scale = 0.0;  // Σ m|v|, Σ m|x||v| + I|ω|
};
// From the state after a step: x_{n+1}, v_{n+1/2}, ω_{n+1/2}.  x_{n+1} × v_{n+1/2} =
// x_n × v_{n+1/2}, and L_n = Σ m x_n × v_{n+1/2} + I ω_{n+1/2} is what the scheme conserves
// exactly when Σ (x × F + M) = 0 (particles/bonded_particle_forces.hpp).
Momenta momenta(const Simulation& sim) {
  const State& s = sim.state();
  const auto& m = sim.network().nodes.mass;
  const auto& inertia = bonded_particles(sim)->spec().inertia;
  Momenta out;
  for (std::size_t i = 0; i < m.size(); ++i) {
    const std::array<double, 3> x{s.x[i], s.y[i], s.z[i]}, v{s.vx[i], s.vy[i], s.vz[i]};
    const std::array<double, 3> w{s.wx[i], s.wy[i], s.wz[i]};
    const double vn = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double xn = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    const double wn = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for (int d = 0; d < 3; ++d) {
      out.linear[d] += m[i] * v[d];
      const int e = (d + 1) % 3, f = (d + 2) % 3;
      out.angular[d] += m[i] * (x[e] * v[f] - x[f] * v[e]) + inertia[i] * w[d];
    }
    out.linear_scale += m[i] * vn;
    out.angular_scale += m[i] * xn * vn + inertia[i] * wn;
  }
  return out;
}

double total_energy(const EnergyLedger& e) {
  return e.kinetic + e.rotational_kinetic + e.elastic + e.elastic_shear + e.elastic_bending +
         e.elastic_twist + e.contact_elastic;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

}  // namespace

TEST_CASE("an isolated bonded cluster conserves momentum, angular momentum and energy",
          "[solver][particles]") {
  const Cluster c = bonded_cluster();
  REQUIRE(c.model.network.bars.size() > 50);
  SolverSettings settings;  // undamped, 0.9 × the bound of the critical step
  Simulation sim(c.model.network, settings, {}, {}, {}, 1,
                 std::make_unique<BondedParticleForces>(c.model.network, c.rot));
  shake(sim, 11);
  REQUIRE(sim.step(true));
  const Momenta m0 = momenta(sim);
  const double e0 = total_energy(sim.last_ledger());
  double worst_p = 0.0, worst_l = 0.0, worst_e = 0.0, max_rot_share = 0.0, max_modes = 0.0;
  const int steps = 3000;
  for (int s = 0; s < steps; ++s) {
    REQUIRE(sim.step(true));
    const Momenta m = momenta(sim);
    for (int d = 0; d < 3; ++d) {
      worst_p = std::max(worst_p, std::abs(m.linear[d] - m0.linear[d]) / m0.linear_scale);
      worst_l = std::max(worst_l, std::abs(m.angular[d] - m0.angular[d]) / m0.angular_scale);
    }
    const EnergyLedger& e = sim.last_ledger();
    worst_e = std::max(worst_e, std::abs(total_energy(e) - e0) / e0);
    max_rot_share = std::max(max_rot_share, e.rotational_kinetic / e0);
    max_modes = std::max(max_modes, (e.elastic_shear + e.elastic_bending + e.elastic_twist) / e0);
  }
  std::printf(
      "bonded cluster: %zu spheres, %zu bonds, %d steps of %.3g s (undamped): momentum drift "
      "%.2e, angular momentum drift %.2e (relative to sum m|v|, sum m|x||v| + I|w|), energy "
      "drift %.2e of E0; rotational kinetic up to %.2f E0, bond-mode energy up to %.2f E0, "
      "broken %zu\n",
      c.model.network.nodes.size(), c.model.network.bars.size(), steps, sim.dt(), worst_p, worst_l,
      worst_e, max_rot_share, max_modes, sim.broken_bar_count());
  CHECK(sim.broken_bar_count() == 0);
  // The rotational terms take part (no test that cannot fail): spins and bond modes carry a
  // good share of the energy.
  CHECK(max_rot_share > 0.05);
  CHECK(max_modes > 0.01);
  // Forces in pairs and Σ (x × F + M) = 0 bond by bond: both momenta are conserved to
  // round-off (measured ~3e-16 of the scale); 1e-12 allows for longer sums, and a missing or
  // wrong moment shows at the size of the bond-mode forces (≫ 1e-6 of the scale).
  CHECK(worst_p < 1e-12);
  CHECK(worst_l < 1e-12);
  // With T = ½ v−·M·v+ (and the same for spins) the ledger closes exactly for a linear system;
  // what is left is the geometric nonlinearity of rotations and bond axes at strains ~1e-6
  // (measured 2.7e-8); 1e-6 bounds it with margin and still catches a missing mode energy or a
  // wrong kinetic form (errors of order (ωΔt)² ~ 0.1).
  CHECK(worst_e < 1e-6);
}

TEST_CASE("a rigid rotation of a bonded cluster loads nothing", "[solver][particles]") {
  const Cluster c = bonded_cluster();
  SolverSettings settings;
  Simulation sim(c.model.network, settings, {}, {}, {}, 1,
                 std::make_unique<BondedParticleForces>(c.model.network, c.rot));
  // Rotate every centre about the cluster's centre by 0.7 rad about (1, 2, 3)/√14 and give every
  // particle that rotation as its orientation: the same bonds, seen from a turned frame.
  State s = sim.state();
  const double k = 1.0 / std::sqrt(14.0);
  const std::array<double, 3> phi{0.7 * k, 1.4 * k, 2.1 * k};
  const Quaternion q = rotation_quaternion(phi);
  const std::array<double, 3> centre{12.5e-3, 22.5e-3, 32.5e-3};
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const auto r = q.rotate({s.x[i] - centre[0], s.y[i] - centre[1], s.z[i] - centre[2]});
    s.x[i] = centre[0] + r[0];
    s.y[i] = centre[1] + r[1];
    s.z[i] = centre[2] + r[2];
    s.qw[i] = q.w;
    s.qx[i] = q.x;
    s.qy[i] = q.y;
    s.qz[i] = q.z;
  }
  sim.load_state(std::move(s));
  REQUIRE(sim.step(true));
  // What a strain (or rotation mismatch) of 1e-12 would give after one step, for the stiffest
  // bond and the lightest particle: the rotated positions carry round-off of ~1e-16 of 35 mm,
  // i.e. ~3e-15 of a bond length, so a correct law stays well below; a law that sees the rigid
  // rotation as deformation (0.7 rad) exceeds it by 11 orders of magnitude.
  double max_ea = 0.0, max_kb = 0.0, min_m = 1e300, min_i = 1e300;
  for (double v : c.model.network.bars.stiffness) max_ea = std::max(max_ea, v);
  for (double v : c.rot.bending_stiffness) max_kb = std::max(max_kb, v);
  for (double v : c.model.network.nodes.mass) min_m = std::min(min_m, v);
  for (double v : c.rot.inertia) min_i = std::min(min_i, v);
  const double v_tol = sim.dt() * max_ea * 1e-12 / min_m;
  const double w_tol = sim.dt() * max_kb * 1e-12 / min_i;
  double max_v = 0.0, max_w = 0.0;
  const State& after = sim.state();
  for (std::size_t i = 0; i < after.vx.size(); ++i) {
    max_v = std::max({max_v, std::abs(after.vx[i]), std::abs(after.vy[i]), std::abs(after.vz[i])});
    max_w = std::max({max_w, std::abs(after.wx[i]), std::abs(after.wy[i]), std::abs(after.wz[i])});
  }
  std::printf(
      "rigid rotation by 0.7 rad: max |v| %.2e m/s (1e-12 strain: %.2e), max |w| %.2e "
      "rad/s (1e-12 rad: %.2e), stored energy %.2e J\n",
      max_v, v_tol, max_w, w_tol,
      sim.last_ledger().elastic + sim.last_ledger().elastic_shear +
          sim.last_ledger().elastic_bending + sim.last_ledger().elastic_twist);
  CHECK(max_v < v_tol);
  CHECK(max_w < w_tol);
}

// 3 threads too: the bond loop splits its slabs and particles per thread (partition_bond_work),
// and an odd count leaves parts of unequal size.
TEST_CASE("particle runs are bit-identical with 1, 2 and 3 threads",
          "[solver][particles][threads]") {
  const Cluster c = bonded_cluster();
  SolverSettings settings;
  settings.damping = 100.0;
  std::vector<State> states;
  std::vector<double> balances;
  for (int threads : {1, 2, 3}) {
    Simulation sim(c.model.network, settings, {}, {}, {}, threads,
                   std::make_unique<BondedParticleForces>(c.model.network, c.rot));
    shake(sim, 5);
    for (int s = 0; s < 300; ++s) REQUIRE(sim.step(s % 10 == 0));
    sim.measure();
    states.push_back(sim.state());
    balances.push_back(sim.last_ledger().balance_error());
  }
  REQUIRE(c.model.network.bars.slab_count() >= 2);
  for (std::size_t k : {1, 2}) {
    const State &a = states[0], &b = states[k];
    CHECK(same_bits(a.x, b.x));
    CHECK(same_bits(a.vy, b.vy));
    CHECK(same_bits(a.wz, b.wz));
    CHECK(same_bits(a.qx, b.qx));
    CHECK(same_bits(a.bar_force, b.bar_force));
    CHECK(same_bits(a.contact_key, b.contact_key));
    CHECK(same_bits(a.contact_sx, b.contact_sx));
    CHECK(std::memcmp(&balances[0], &balances[k], sizeof(double)) == 0);
  }
}

namespace {

// Two equal unbonded spheres (r = 1 mm, ρ = 2500 kg/m³), sphere 2 approaching sphere 1 (at
// rest) along −x at v_n with a tangential (y) velocity v_t; linear contact k_n = k_t = 1e6 N/m;
// 400 steps per contact.  Returns T_end/T_0 and the ledger's worst |balance| / T_0.
struct Impact {
  double energy_ratio = 0.0, worst_balance = 0.0, friction = 0.0, spin = 0.0;
};
Impact impact(double mu, double vn, double vt, bool threads2 = false) {
  const double r = 1e-3;
  Packing p;
  p.dimension = 3;
  p.add(0.0, 0.0, 0.0, r);
  p.add(2.0 * r + 1e-6, 0.0, 0.0, r);
  ParticleMaterial mat = rock();
  const ParticleModel pm = build_particle_model(p, mat);
  REQUIRE(pm.network.bars.size() == 0);
  const BondedParticleSpec rot = bonded_particle_spec(pm, linear_contact(1e6, mu));
  const double m = pm.network.nodes.mass[0];
  const double contact_time = std::numbers::pi * std::sqrt(0.5 * m / 1e6);
  SolverSettings settings;
  settings.time_step = contact_time / 400.0;
  Simulation sim(pm.network, settings, {}, {}, {}, threads2 ? 2 : 1,
                 std::make_unique<BondedParticleForces>(pm.network, rot));
  State s = sim.state();
  s.vx[1] = -vn;
  s.vy[1] = vt;
  sim.load_state(std::move(s));
  const double t0 = 0.5 * m * (vn * vn + vt * vt);
  Impact out;
  // Until well after separation: 1 µm gap at v_n, the contact, and as long again.  The initial
  // kinetic energy was given, not worked in: the balance is −T_0 at the start and must stay so.
  const int steps = static_cast<int>((1e-6 / vn + 2.0 * contact_time) / sim.dt());
  double start = 0.0;
  for (int k = 0; k < steps; ++k) {
    REQUIRE(sim.step(true));
    if (k == 0) start = sim.last_ledger().balance_error();
    out.worst_balance =
        std::max(out.worst_balance, std::abs(sim.last_ledger().balance_error() - start) / t0);
  }
  sim.measure();
  const EnergyLedger& e = sim.last_ledger();
  CHECK(bonded_particles(sim)->active_contacts() == 0);  // separated
  out.energy_ratio = (e.kinetic + e.rotational_kinetic) / t0;
  out.friction = e.friction / t0;
  out.spin = sim.state().wz[1];
  return out;
}

}  // namespace

TEST_CASE("a head-on elastic impact through the solver conserves energy",
          "[solver][particles][contact]") {
  const Impact r = impact(0.0, 2.0, 0.0);
  std::printf(
      "head-on elastic impact (400 steps per contact): T_end/T_0 - 1 = %.2e, worst "
      "|balance| %.2e of T_0\n",
      r.energy_ratio - 1.0, r.worst_balance);
  // Central differences on a linear spring: the energy after separation is exact to O((ωΔt)²)
  // ~ (π/400)² = 6e-5 at entry and exit; 1e-4 bounds it.
  CHECK(std::abs(r.energy_ratio - 1.0) < 1e-4);
  CHECK(r.worst_balance < 1e-4);
}

TEST_CASE("an oblique frictional impact through the solver loses what sliding predicts",
          "[solver][particles][contact]") {
  // μ = 0.3, v_n = 2 m/s, v_t = 6 m/s.  Elastic normal impulse J_n = 2·m_red·v_n = m·v_n, sliding
  // tangential impulse J_t = μ J_n.  The slip velocity at the contact point changes by
  // J_t·(1/m + 1/m + r²/I + r²/I) = 7 J_t/m (solid spheres, I = 0.4 m r²) = 4.2 m/s < 6 m/s: the
  // contact slides throughout, so friction dissipates J_t·(v_t − ½·4.2 m/s) = 2.34·m J of
  // T_0 = ½ m (v_n² + v_t²) = 20·m J: 0.117 of T_0 (3.24/20 = 0.162 if the spheres could not
  // spin — the spin is what the solver adds over the law test of tests/particles).
  const double mu = 0.3, vn = 2.0, vt = 6.0;
  const double jt = mu * vn;  // per unit mass
  const double expected = jt * (vt - 0.5 * 7.0 * jt) / (0.5 * (vn * vn + vt * vt));
  const Impact r = impact(mu, vn, vt);
  std::printf(
      "oblique frictional impact: loss %.5f of T_0 (sliding estimate with spin %.5f), "
      "friction work %.5f, worst |balance| %.2e of T_0, spin of sphere 2 %.1f rad/s\n",
      1.0 - r.energy_ratio, expected, r.friction, r.worst_balance, r.spin);
  // The estimate ignores the stick phase of the spring at first touch and the O(Δt) entry and
  // exit steps: 2% of the loss covers both at 400 steps per contact (as tests/particles).
  CHECK(1.0 - r.energy_ratio == Approx(expected).epsilon(0.02));
  // First law through the solver: the kinetic energy lost is the friction work.
  CHECK(std::abs(1.0 - r.energy_ratio - r.friction) < 2e-3);
  CHECK(r.worst_balance < 2e-3);
  // Sphere 2 spins: friction on it acts along −y at its contact point on −x of its centre,
  // torque (−r, 0, 0) × (0, −F, 0) along +z.
  CHECK(r.spin > 0.0);
}

TEST_CASE("a particle run restarted from a checkpoint file continues bit-identically",
          "[solver][particles][checkpoint]") {
  // Through io/checkpoint.cpp: spins, orientations, bond-mode dissipation and the contact springs
  // (by key) are state; the neighbour list is rebuilt at the loaded positions.  A frictional
  // impact of two particles next to the cluster keeps a contact spring loaded at the checkpoint.
  const Cluster c = bonded_cluster();
  SolverSettings settings;
  settings.damping = 50.0;
  const auto run = [&](int first, int second, bool restart) {
    Simulation sim(c.model.network, settings, {}, {}, {}, 1,
                   std::make_unique<BondedParticleForces>(c.model.network, c.rot));
    shake(sim, 3);
    State s = sim.state();
    // Squeeze the cluster towards its centre at up to 10 m/s: bonds break, contacts close.
    for (std::size_t i = 0; i < s.vx.size(); ++i) {
      s.vx[i] += -4000.0 * (s.x[i] - 12.5e-3);
      s.vy[i] += -4000.0 * (s.y[i] - 22.5e-3);
    }
    sim.load_state(std::move(s));
    for (int k = 0; k < first; ++k) REQUIRE(sim.step(k % 7 == 0));
    if (restart) {
      const auto dir = std::filesystem::temp_directory_path() / "ldem_particle_restart";
      std::filesystem::create_directories(dir);
      Checkpoint cp;
      cp.state = sim.state();
      write_checkpoint(dir, cp);
      Simulation again(c.model.network, settings, {}, {}, {}, 1,
                       std::make_unique<BondedParticleForces>(c.model.network, c.rot));
      again.load_state(read_checkpoint(dir).state);
      for (int k = first; k < first + second; ++k) REQUIRE(again.step(k % 7 == 0));
      again.measure();
      return std::make_pair(again.state(), again.last_ledger().balance_error());
    }
    for (int k = first; k < first + second; ++k) REQUIRE(sim.step(k % 7 == 0));
    sim.measure();
    std::size_t loaded = 0;
    for (std::size_t k = 0; k < sim.state().contact_sx.size(); ++k) {
      loaded += sim.state().contact_sx[k] != 0.0 || sim.state().contact_sy[k] != 0.0;
    }
    INFO("contact springs loaded at the end: " << loaded);
    CHECK(loaded > 0);  // the restart has springs to carry
    return std::make_pair(sim.state(), sim.last_ledger().balance_error());
  };
  const auto straight = run(400, 400, false);
  const auto restarted = run(400, 400, true);
  const State &a = straight.first, &b = restarted.first;
  CHECK(same_bits(a.x, b.x));
  CHECK(same_bits(a.vx, b.vx));
  CHECK(same_bits(a.wz, b.wz));
  CHECK(same_bits(a.qw, b.qw));
  CHECK(same_bits(a.bond_dissipation, b.bond_dissipation));
  CHECK(std::memcmp(&straight.second, &restarted.second, sizeof(double)) == 0);
}
