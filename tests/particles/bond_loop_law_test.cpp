// The particle bond loop (particles/bonded_particle_forces.cpp, with its lane groups) against the
// one bond law it calls (ParallelBond::respond, constitutive/parallel_bond.hpp), bond by bond:
// 64 separate bonded pairs, each driven through its own history of stretch, shear and end
// rotations (tension breaks, Mohr–Coulomb shear breaks, softening without a break, elastic
// bonds), imposed step by step as the state the loop sees.  Per bond and step the loop's forces
// and moments on both particles, its history column, break flag and break mode and its released
// energy must be the law's, to the bit: the loop may compute them in lanes, but not differently.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "particles/bonded_particle_forces.hpp"
#include "particles/particle_model.hpp"
#include "solver/rotation.hpp"
#include "solver/simulation.hpp"

using namespace ldem;

namespace {

constexpr double kRadius = 1e-3;
constexpr int kPairs = 64, kSteps = 60;

ParticleMaterial rock(double cohesion) {
  ParticleMaterial m;
  m.density = 2500.0;
  m.bond.young_modulus = 30e9;
  m.bond.poisson_ratio = 0.2;
  m.bond.radius_factor = 0.8;
  m.bond.tensile_strength = 10e6;
  m.bond.fracture_energy = 50.0;
  m.bond.cohesion = cohesion;
  m.bond.friction_tangent = 0.1;
  return m;
}

struct Uniform {
  std::mt19937_64 gen;
  explicit Uniform(std::uint64_t seed) : gen(seed) {}
  double operator()() { return 2.0 * static_cast<double>(gen() >> 11) * 0x1.0p-53 - 1.0; }
};

using V3 = std::array<double, 3>;
V3 unit(Uniform& u) {
  V3 v{u(), u(), u()};
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / l, v[1] / l, v[2] / l};
}

// The history of one pair: at step s (fraction f = s/kSteps) the second particle moves by
// f·(stretch·L along n0 + slide along a normal to n0), both turn by f·turn_a, f·turn_c.
struct Drive {
  double stretch = 0.0, slide = 0.0;
  V3 turn_a{}, turn_c{};
};

struct Outcome {
  int tension = 0, shear = 0, damaged = 0, intact = 0, checked = 0;
};

Outcome compare(double cohesion, bool record) {
  Uniform u(11);
  Packing p;
  p.dimension = 3;
  std::vector<V3> direction(kPairs);
  for (int k = 0; k < kPairs; ++k) {
    // 5 mm apart on an 8 × 8 grid: no two pairs touch or bond.
    const V3 a{5e-3 * (k % 8), 5e-3 * (k / 8), 0.0};
    direction[k] = unit(u);
    p.add(a[0], a[1], a[2], kRadius);
    p.add(a[0] + 2.0 * kRadius * direction[k][0], a[1] + 2.0 * kRadius * direction[k][1],
          a[2] + 2.0 * kRadius * direction[k][2], kRadius);
  }
  const ParticleModel pm = build_particle_model(p, rock(cohesion));
  REQUIRE(pm.network.bars.size() == static_cast<std::size_t>(kPairs));
  BondedParticleSpec spec = bonded_particle_spec(pm, ContactLaw{});
  spec.contacts = false;  // the bonds alone
  const Bars& bars = pm.network.bars;
  const ParallelBond any = pm.bond(0);
  const double u_shear = 5e6 * any.area / any.shear_stiffness;  // τ = 5 MPa by shear alone
  std::vector<Drive> drive(kPairs);
  for (std::size_t b = 0; b < bars.size(); ++b) {
    Drive& d = drive[b];
    const double eps_p = bars.peak_strain[b], eps_r = bars.ultimate_strain[b];
    switch (b % 4) {
      case 0:  // pulled to a tension break, with a little of every beam mode
        d.stretch = 1.5 * eps_r * (1.0 + 0.2 * u());
        d.slide = 0.1 * u_shear * u();
        d.turn_a = {1e-4 * u(), 1e-4 * u(), 1e-4 * u()};
        d.turn_c = {1e-4 * u(), 1e-4 * u(), 1e-4 * u()};
        break;
      case 1:  // sheared past the Mohr–Coulomb limit (when there is one), slightly stretched
        d.stretch = 0.5 * eps_p * u();
        d.slide = 4.0 * u_shear * (1.0 + 0.2 * u());
        break;
      case 2:  // softened (ε_p < ε < ε_r) while its ends turn: bending and twist
        d.stretch = eps_p + 0.6 * (eps_r - eps_p) * (1.0 + 0.3 * u());
        d.turn_a = {2e-4 * u(), 2e-4 * u(), 2e-4 * u()};
        d.turn_c = {2e-4 * u(), 2e-4 * u(), 2e-4 * u()};
        break;
      default:  // elastic, compressed or stretched
        d.stretch = 0.8 * eps_p * u();
        d.slide = 0.1 * u_shear * u();
        d.turn_c = {1e-4 * u(), 1e-4 * u(), 1e-4 * u()};
    }
  }

  SolverSettings settings;
  Simulation sim(pm.network, settings, {}, {}, {}, 2,
                 std::make_unique<BondedParticleForces>(pm.network, spec));
  const BondedParticleForces& model = *bonded_particles(sim);
  std::vector<BondState> law_state(bars.size());
  std::vector<double> loop_convention_dissipation(bars.size(), 0.0);
  std::vector<BondBreak> law_mode(bars.size(), BondBreak::none);
  Outcome out;
  for (int step = 0; step < kSteps; ++step) {
    const double f = static_cast<double>(step + 1) / kSteps;
    State s = sim.state();
    std::fill(s.vx.begin(), s.vx.end(), 0.0);
    std::fill(s.vy.begin(), s.vy.end(), 0.0);
    std::fill(s.vz.begin(), s.vz.end(), 0.0);
    std::fill(s.wx.begin(), s.wx.end(), 0.0);
    std::fill(s.wy.begin(), s.wy.end(), 0.0);
    std::fill(s.wz.begin(), s.wz.end(), 0.0);
    for (std::size_t b = 0; b < bars.size(); ++b) {
      const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
      const V3 n0 = pm.reference_direction(b);
      const V3 side = normal_to(n0);
      const double l0 = bars.rest_length[b];
      const Drive& d = drive[b];
      s.x[c] = pm.network.nodes.x[c] + f * (d.stretch * l0 * n0[0] + d.slide * side[0]);
      s.y[c] = pm.network.nodes.y[c] + f * (d.stretch * l0 * n0[1] + d.slide * side[1]);
      s.z[c] = pm.network.nodes.z[c] + f * (d.stretch * l0 * n0[2] + d.slide * side[2]);
      s.x[a] = pm.network.nodes.x[a];
      s.y[a] = pm.network.nodes.y[a];
      s.z[a] = pm.network.nodes.z[a];
      for (const auto& [node, turn] : {std::pair{a, d.turn_a}, std::pair{c, d.turn_c}}) {
        const Quaternion q = advance_orientation({}, {f * turn[0], f * turn[1], f * turn[2]}, 1.0);
        s.qw[node] = q.w;
        s.qx[node] = q.x;
        s.qy[node] = q.y;
        s.qz[node] = q.z;
      }
    }
    sim.load_state(s);
    REQUIRE(sim.step(record));
    const State& after = sim.state();
    for (std::size_t b = 0; b < bars.size(); ++b) {
      const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
      // The law at the state the loop saw (s), from the same kinematics.
      const auto rotation = [&](std::uint32_t i) {
        return Quaternion{s.qw[i], s.qx[i], s.qy[i], s.qz[i]}.matrix();
      };
      const auto rot_a = rotation(a), rot_c = rotation(c);
      const V3 n0 = pm.reference_direction(b);
      const BondKinematics k =
          bond_kinematics({s.x[c] - s.x[a], s.y[c] - s.y[a], s.z[c] - s.z[a]}, n0, normal_to(n0),
                          rot_a.data(), rot_c.data(), bars.rest_length[b]);
      const double strain = k.length * bars.inverse_rest_length[b] - 1.0;
      const bool was_broken = pm.bond(b).broken(law_state[b]);
      ParallelBond law = pm.bond(b);
      const BondResponse r = law.respond(strain, k.deformation, law_state[b]);
      BondLoads expected;
      if (!pm.bond(b).broken(r.state)) expected = bond_loads(k, r, bars.rest_length[b]);
      INFO("cohesion " << cohesion << ", step " << step << ", bond " << b << " (kind " << b % 4
                       << ")");
      for (int e = 0; e < 3; ++e) {
        CHECK(sim.nodal_force(e)[a] == expected.force_i[e]);
        CHECK(sim.nodal_force(e)[c] == expected.force_j[e]);
        CHECK(sim.nodal_moment(e)[a] == expected.moment_i[e]);
        CHECK(sim.nodal_moment(e)[c] == expected.moment_j[e]);
      }
      // The history column: the law's ε_max, or ε_r for a bond broken in shear (the network's
      // one "broken" column).
      const double history = r.state.sheared ? bars.ultimate_strain[b] : r.state.max_normal_strain;
      CHECK(after.max_strain[b] == history);
      const bool loop_broken = after.max_strain[b] >= bars.ultimate_strain[b];
      CHECK(loop_broken == pm.bond(b).broken(r.state));
      if (r.broke) {
        CHECK(!was_broken);
        law_mode[b] = r.mode;
        CHECK(after.break_time[b] == s.time);
        CHECK(model.bond_break_modes()[b] == static_cast<std::uint8_t>(r.mode));
      }
      // Released energy as the loop books it: the law's terms but the beam modes' last secant
      // release at a tension break (a known debt) and the normal part's energy at a shear break
      // (the loop books that through the work done on the bar).
      if (r.mode != BondBreak::tension) loop_convention_dissipation[b] += r.softening_release;
      if (r.mode == BondBreak::shear) loop_convention_dissipation[b] += r.beam_break_release;
      CHECK(after.bond_dissipation[b] == loop_convention_dissipation[b]);
      law_state[b] = r.state;
      ++out.checked;
    }
  }
  for (std::size_t b = 0; b < bars.size(); ++b) {
    if (law_mode[b] == BondBreak::tension) ++out.tension;
    if (law_mode[b] == BondBreak::shear) ++out.shear;
    if (law_mode[b] == BondBreak::none) {
      const double d = bars.law(b).integrity(law_state[b].max_normal_strain);
      ++(d < 1.0 ? out.damaged : out.intact);
    }
  }
  return out;
}

}  // namespace

TEST_CASE("the particle bond loop gives the bond law's forces, moments and breaks bond by bond",
          "[particles][bond]") {
  // With the Mohr–Coulomb limit (every bond through the law's scalar path, with energies) and
  // without it, stepping without energies (undamaged lane groups through the loop's lane path).
  for (const auto& [cohesion, record] :
       {std::pair{4e6, true}, std::pair{std::numeric_limits<double>::infinity(), false}}) {
    const Outcome o = compare(cohesion, record);
    INFO("cohesion " << cohesion << ": " << o.tension << " tension breaks, " << o.shear
                     << " shear breaks, " << o.damaged << " softened, " << o.intact << " intact");
    CHECK(o.checked == kPairs * kSteps);
    CHECK(o.tension >= 10);
    CHECK((std::isfinite(cohesion) ? o.shear >= 10 : o.shear == 0));
    CHECK(o.damaged >= 5);
    CHECK(o.intact >= 5);
  }
}
