// The parallel-bond law (constitutive/parallel_bond.hpp), through its kinematics: force and
// moment = −gradient of the bond energy for each mode, closed-form mode energies, no force under
// a rigid motion, angular momentum balance, fracture energy G_f·A_b, Mohr–Coulomb limit.
#include "constitutive/parallel_bond.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "solver/rotation.hpp"

using namespace ldem;
using V3 = std::array<double, 3>;
using M3 = std::array<double, 9>;

namespace {

// A concrete-like bond between particles of 1.0 and 0.7 mm: E = 30 GPa, σ_t = 10 MPa
// (ε_p = 3.3e-4), G_f = 50 J/m² (ε_r = 5.9e-3, k_r ≈ 18).
BondMaterial concrete() {
  BondMaterial m;
  m.young_modulus = 30e9;
  m.poisson_ratio = 0.2;
  m.radius_factor = 1.0;
  m.tensile_strength = 10e6;
  m.fracture_energy = 50.0;
  return m;
}
constexpr double kRi = 1.0e-3, kRj = 0.7e-3, kLength = kRi + kRj;

M3 matrix_of(const V3& phi) {
  return rotation_quaternion(phi).matrix();
}
M3 multiply(const M3& a, const M3& b) {
  M3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return c;
}
V3 rotate_by(const M3& m, const V3& v) {
  return parallel_bond_detail::apply(m, v);
}
V3 unit(V3 v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / n, v[1] / n, v[2] / n};
}
double norm(const V3& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

// The pair: positions, rotations relative to the reference orientation, reference direction.
struct Pair {
  V3 xi, xj, n0;
  M3 qi{1, 0, 0, 0, 1, 0, 0, 0, 1}, qj{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

BondPose pose_of(const Pair& p) {
  BondPose pose;
  pose.separation = {p.xj[0] - p.xi[0], p.xj[1] - p.xi[1], p.xj[2] - p.xi[2]};
  pose.reference_direction = p.n0;
  pose.rotation_i = p.qi;
  pose.rotation_j = p.qj;
  return pose;
}

double energy(const ParallelBond& b, const Pair& p, const BondState& s) {
  return b.evaluate(bond_kinematics(pose_of(p), b.rest_length).deformation, s).stored_energy();
}

BondLoads loads(const ParallelBond& b, const Pair& p, const BondState& s) {
  const BondKinematics k = bond_kinematics(pose_of(p), b.rest_length);
  return bond_loads(k, b.evaluate(k.deformation, s), b.rest_length);
}

// Central differences of the energy in the 12 degrees of freedom (x_i, x_j, δφ_i, δφ_j, world
// frame) against the loads.  Steps: h_x = 1e-11 m (1e-8 of L, ≪ the deformations of 1e-7 m) and
// h_φ = 1e-8 rad; the truncation error O(h²·E''') is then ~1e-9 of the force and the round-off
// ε·E/h ~1e-9 of it too, so 1e-6 of the largest load is a safe but sharp tolerance.
void check_gradient(const ParallelBond& b, const Pair& p, const BondState& s) {
  const BondLoads l = loads(b, p, s);
  const V3* analytic[4] = {&l.force_i, &l.force_j, &l.moment_i, &l.moment_j};
  double scale_force = 0.0, scale_moment = 0.0;
  for (int k = 0; k < 3; ++k) {
    scale_force = std::max({scale_force, std::abs(l.force_i[k]), std::abs(l.force_j[k])});
    scale_moment = std::max({scale_moment, std::abs(l.moment_i[k]), std::abs(l.moment_j[k])});
  }
  // One scale for both: a mode that loads only moments (twist) has forces at round-off, which
  // are compared with the moments over L (and vice versa).
  scale_force = std::max(scale_force, scale_moment / b.rest_length);
  scale_moment = scale_force * b.rest_length;
  for (int dof = 0; dof < 4; ++dof) {
    for (int k = 0; k < 3; ++k) {
      const bool rotation = dof >= 2;
      const double h = rotation ? 1e-8 : 1e-11;
      Pair plus = p, minus = p;
      V3 e{};
      e[k] = h;
      const V3 me = {-e[0], -e[1], -e[2]};
      if (dof == 0) {
        plus.xi[k] += h;
        minus.xi[k] -= h;
      } else if (dof == 1) {
        plus.xj[k] += h;
        minus.xj[k] -= h;
      } else if (dof == 2) {
        plus.qi = multiply(matrix_of(e), p.qi);
        minus.qi = multiply(matrix_of(me), p.qi);
      } else {
        plus.qj = multiply(matrix_of(e), p.qj);
        minus.qj = multiply(matrix_of(me), p.qj);
      }
      const double numeric = -(energy(b, plus, s) - energy(b, minus, s)) / (2.0 * h);
      const double scale = rotation ? scale_moment : scale_force;
      INFO("dof group " << dof << " component " << k << ": analytic " << (*analytic[dof])[k]
                        << ", numeric " << numeric);
      CHECK(std::abs((*analytic[dof])[k] - numeric) <= 1e-6 * scale + 1e-300);
    }
  }
}

// The reference pair along a skew direction, then deformed.
Pair reference_pair() {
  Pair p;
  p.n0 = unit({1.0, 0.3, -0.2});
  p.xi = {1e-4, 2e-4, 3e-4};
  p.xj = {p.xi[0] + kLength * p.n0[0], p.xi[1] + kLength * p.n0[1], p.xi[2] + kLength * p.n0[2]};
  return p;
}

}  // namespace

TEST_CASE("parallel bond stiffnesses are the Euler-Bernoulli beam values", "[particles][bond]") {
  const ParallelBond b = make_parallel_bond(concrete(), kRi, kRj, kLength, 3);
  const double rb = kRj, e = 30e9, g = e / 2.4;
  const double a = std::numbers::pi * rb * rb, i = std::numbers::pi * std::pow(rb, 4) / 4.0;
  CHECK(b.bond_radius == rb);  // λ = 1: the smaller radius
  CHECK(b.normal.stiffness == Approx(e * a).epsilon(1e-14));
  CHECK(b.shear_stiffness == Approx(12.0 * e * i / std::pow(kLength, 3)).epsilon(1e-14));
  CHECK(b.bending_stiffness == Approx(e * i / kLength).epsilon(1e-14));
  CHECK(b.twist_stiffness == Approx(g * 2.0 * i / kLength).epsilon(1e-14));
  CHECK(b.normal.peak_strain == Approx(10e6 / e).epsilon(1e-14));
  // ½·EA·ε_p·ε_r·L = G_f·A exactly (the Rocha fracture work).
  CHECK(b.normal.fracture_work(kLength) == Approx(50.0 * a).epsilon(1e-14));
  // 2D: section 2R_b × t, I = (2/3) R_b³ t, no twist.
  const ParallelBond p = make_parallel_bond(concrete(), kRi, kRj, kLength, 2);
  CHECK(p.area == Approx(2.0 * rb).epsilon(1e-14));
  CHECK(p.bending_stiffness == Approx(e * 2.0 / 3.0 * rb * rb * rb / kLength).epsilon(1e-14));
  CHECK(p.twist_stiffness == 0.0);
  // Snap-back refused with the admissible length in the message.
  BondMaterial brittle = concrete();
  brittle.fracture_energy = 1e-3;
  CHECK_THROWS_WITH(make_parallel_bond(brittle, kRi, kRj, kLength, 3),
                    Catch::Contains("snap-back"));
}

TEST_CASE("each bond mode alone has its closed-form energy and force = -dE/dx",
          "[particles][bond]") {
  const ParallelBond b = make_parallel_bond(concrete(), kRi, kRj, kLength, 3);
  const BondState fresh;
  const Pair ref = reference_pair();
  const V3 n0 = ref.n0;
  const V3 t = normal_to(n0);
  const V3 t2 = parallel_bond_detail::cross(n0, t);
  const double u = 2e-7;      // 1.2e-4 strain, below ε_p = 3.3e-4: elastic
  const double angle = 1e-4;  // rad
  // Closed forms hold to first order in the deformation: relative error O(angle) ≈ 1e-4, so
  // 1e-3 tells a right formula from a wrong factor (the nearest wrong ones differ by ≥ 25%).
  const double closed_form_tolerance = 1e-3;
  SECTION("normal") {
    Pair p = ref;
    for (int k = 0; k < 3; ++k) p.xj[k] += u * n0[k];
    const auto r = b.evaluate(bond_kinematics(pose_of(p), kLength).deformation, fresh);
    CHECK(r.energy_normal == Approx(0.5 * b.normal.stiffness / kLength * u * u).epsilon(1e-6));
    CHECK(r.energy_shear + r.energy_bending + r.energy_twist <= 1e-20 * r.energy_normal + 1e-300);
    check_gradient(b, p, fresh);
  }
  SECTION("shear: transverse offset, no rotation") {
    Pair p = ref;
    for (int k = 0; k < 3; ++k) p.xj[k] += u * t[k];
    const auto r = b.evaluate(bond_kinematics(pose_of(p), kLength).deformation, fresh);
    CHECK(r.energy_shear == Approx(0.5 * b.shear_stiffness * u * u).epsilon(closed_form_tolerance));
    CHECK(r.energy_bending <= 1e-12 * r.energy_shear);
    check_gradient(b, p, fresh);
  }
  SECTION("bending: opposite end rotations") {
    Pair p = ref;
    p.qi = matrix_of({-angle * t2[0], -angle * t2[1], -angle * t2[2]});
    p.qj = matrix_of({angle * t2[0], angle * t2[1], angle * t2[2]});
    const auto r = b.evaluate(bond_kinematics(pose_of(p), kLength).deformation, fresh);
    // θ_b = 2·angle.
    CHECK(r.energy_bending ==
          Approx(0.5 * b.bending_stiffness * 4.0 * angle * angle).epsilon(closed_form_tolerance));
    CHECK(r.energy_shear <= 1e-12 * r.energy_bending);
    check_gradient(b, p, fresh);
  }
  SECTION("twist: opposite rotations about the axis") {
    Pair p = ref;
    p.qi = matrix_of({-angle * n0[0], -angle * n0[1], -angle * n0[2]});
    p.qj = matrix_of({angle * n0[0], angle * n0[1], angle * n0[2]});
    const auto r = b.evaluate(bond_kinematics(pose_of(p), kLength).deformation, fresh);
    CHECK(r.energy_twist ==
          Approx(0.5 * b.twist_stiffness * 4.0 * angle * angle).epsilon(closed_form_tolerance));
    CHECK(r.energy_shear + r.energy_bending <= 1e-12 * r.energy_twist);
    check_gradient(b, p, fresh);
  }
  SECTION("all modes together, intact and on a damaged (secant) branch") {
    Pair p = ref;
    for (int k = 0; k < 3; ++k) p.xj[k] += 0.5 * u * n0[k] + 0.7 * u * t[k] - 0.4 * u * t2[k];
    p.qi = matrix_of({3e-5, -7e-5, 2e-5});
    p.qj = matrix_of({-4e-5, 1e-5, 6e-5});
    check_gradient(b, p, fresh);
    BondState damaged;
    damaged.max_normal_strain = 2.0 * b.normal.peak_strain;  // softened, strain below ε_max
    check_gradient(b, p, damaged);
    const auto r = b.evaluate(bond_kinematics(pose_of(p), kLength).deformation, damaged);
    CHECK(r.state.max_normal_strain == damaged.max_normal_strain);  // no new damage
  }
}

TEST_CASE("a rigid motion of the pair gives no force; loads turn with the pair",
          "[particles][bond]") {
  const ParallelBond b = make_parallel_bond(concrete(), kRi, kRj, kLength, 3);
  const BondState fresh;
  const double peak_force = b.normal.stiffness * b.normal.peak_strain;
  const M3 q = matrix_of({0.6, -1.1, 0.4});  // a large rotation, 1.33 rad
  const V3 shift = {3e-3, -1e-3, 2e-3};
  // Undeformed pair rotated and translated: the deformation is round-off of the rotated
  // coordinates (a few ulps of L), so the loads are ~1e-13 of the peak force; 1e-10 allows 1000×.
  Pair p = reference_pair();
  Pair moved = p;
  moved.xi = rotate_by(q, p.xi);
  moved.xj = rotate_by(q, p.xj);
  for (int k = 0; k < 3; ++k) {
    moved.xi[k] += shift[k];
    moved.xj[k] += shift[k];
  }
  moved.qi = q;
  moved.qj = q;
  const BondLoads l0 = loads(b, moved, fresh);
  for (const V3* f : {&l0.force_i, &l0.force_j}) CHECK(norm(*f) <= 1e-10 * peak_force);
  for (const V3* m : {&l0.moment_i, &l0.moment_j}) CHECK(norm(*m) <= 1e-10 * peak_force * kLength);

  // A deformed pair: the same energy and rotated loads after the rigid motion.
  Pair d = p;
  const V3 t = normal_to(p.n0);
  for (int k = 0; k < 3; ++k) d.xj[k] += 1e-7 * (p.n0[k] + t[k]);
  d.qi = matrix_of({2e-5, 5e-5, -3e-5});
  d.qj = matrix_of({-6e-5, 1e-5, 2e-5});
  Pair dm = d;
  dm.xi = rotate_by(q, d.xi);
  dm.xj = rotate_by(q, d.xj);
  dm.qi = multiply(q, d.qi);
  dm.qj = multiply(q, d.qj);
  CHECK(energy(b, dm, fresh) == Approx(energy(b, d, fresh)).epsilon(1e-9));
  const BondLoads a = loads(b, d, fresh), r = loads(b, dm, fresh);
  const V3 fa = rotate_by(q, a.force_j), ma = rotate_by(q, a.moment_i);
  const double fscale = norm(a.force_j), mscale = norm(a.moment_i);
  for (int k = 0; k < 3; ++k) {
    CHECK(std::abs(r.force_j[k] - fa[k]) <= 1e-8 * fscale);
    CHECK(std::abs(r.moment_i[k] - ma[k]) <= 1e-8 * mscale);
  }
}

TEST_CASE("bond loads conserve linear and angular momentum", "[particles][bond]") {
  const ParallelBond b = make_parallel_bond(concrete(), kRi, kRj, kLength, 3);
  Pair p = reference_pair();
  const V3 t = normal_to(p.n0);
  for (int k = 0; k < 3; ++k) p.xj[k] += 1.5e-7 * p.n0[k] - 0.8e-7 * t[k];
  p.qi = matrix_of({5e-5, -2e-5, 4e-5});
  p.qj = matrix_of({-1e-5, 6e-5, -3e-5});
  const BondLoads l = loads(b, p, BondState{});
  using parallel_bond_detail::add;
  using parallel_bond_detail::cross;
  const V3 total_moment =
      add(add(cross(p.xi, l.force_i), cross(p.xj, l.force_j)), add(l.moment_i, l.moment_j));
  // Σ x × f + Σ m = 0 follows from the energy's invariance under rotation (Noether); the terms
  // are ~|x|·|f|, so the round-off bound is a few ulps of that: 1e-12 of it is ample.
  const double scale = norm(l.force_j) * norm(p.xj) + norm(l.moment_i) + norm(l.moment_j);
  CHECK(norm(total_moment) <= 1e-12 * scale);
}

TEST_CASE("a bond pulled to failure dissipates G_f*A_b plus its other modes' energy",
          "[particles][bond]") {
  const ParallelBond b = make_parallel_bond(concrete(), kRi, kRj, kLength, 3);
  const double gf_area = 50.0 * b.area;
  for (const double shear : {0.0, 3e-8}) {
    BondState s;
    BondDeformation q;
    q.shear = {shear, 0.0, 0.0};
    q.bending = {1e-5, -2e-5, 0.0};
    q.twist = 1e-5;
    const double other_modes = 0.5 * b.shear_stiffness * shear * shear +
                               0.5 * b.bending_stiffness * 5e-10 + 0.5 * b.twist_stiffness * 1e-10;
    const double ultimate = b.normal.ultimate_strain * kLength;
    bool broke = false;
    for (int step = 1; step <= 1200 && !broke; ++step) {
      q.normal_elongation = ultimate * step / 1000.0;
      const BondResponse r = b.evaluate(q, s);
      // Stored energy never grows on the softening branch beyond what the envelope allows.
      CHECK(r.stored_energy() >= 0.0);
      s = r.state;
      broke = r.broke;
    }
    INFO("shear displacement " << shear);
    REQUIRE(b.broken(s));
    // To round-off: the Rocha work is a closed form of ε_r, and the other modes release
    // (d_before − d)·W in steps that telescope to W.
    CHECK(b.dissipated_energy(s) == Approx(gf_area + other_modes).epsilon(1e-12));
    // Broken: nothing is carried, compression included (the contact law takes over).
    q.normal_elongation = -1e-7;
    const BondResponse after = b.evaluate(q, s);
    CHECK(after.normal_force == 0.0);
    CHECK(after.stored_energy() == 0.0);
    CHECK(after.shear_force[0] == 0.0);
  }
}

TEST_CASE("the Mohr-Coulomb limit breaks a bond at tau = c + sigma_c tan(phi)",
          "[particles][bond]") {
  BondMaterial m = concrete();
  m.cohesion = 2e6;
  m.friction_tangent = std::tan(30.0 * std::numbers::pi / 180.0);
  const ParallelBond b = make_parallel_bond(m, kRi, kRj, kLength, 3);
  // Held at three normal stresses (compression, none, tension below the tensile strength), the
  // shear displacement grows in steps of 1/2000 of the expected limit, so the break must come
  // within one step of it.
  for (const double normal_strain : {-2e-4, 0.0, 1e-4}) {
    const double sigma_c = -b.normal.stiffness * normal_strain / b.area;
    const double tau_limit = m.cohesion + sigma_c * m.friction_tangent;
    const double u_limit = tau_limit * b.area / b.shear_stiffness;
    BondState s;
    BondDeformation q;
    q.normal_elongation = normal_strain * kLength;
    double u_break = 0.0, stored_before = 0.0;
    for (int step = 1; step <= 4000; ++step) {
      q.shear = {0.6 * u_limit * step / 2000.0, 0.8 * u_limit * step / 2000.0, 0.0};
      const BondResponse r = b.evaluate(q, s);
      if (r.broke) {
        u_break = std::hypot(q.shear[0], q.shear[1], q.shear[2]);
        CHECK(r.state.sheared);
        // Brittle: what was stored at the break is dissipated.
        CHECK(b.dissipated_energy(r.state) ==
              Approx(stored_before).epsilon(2e-3));  // one step of 1/2000 in u, 2/2000 in E
        s = r.state;
        break;
      }
      stored_before = r.stored_energy();
      s = r.state;
    }
    INFO("normal strain " << normal_strain << ", expected limit " << u_limit);
    CHECK(u_break > u_limit);
    CHECK(u_break <= u_limit * (1.0 + 1.0 / 2000.0 + 1e-12));
    CHECK(b.broken(s));
  }
}
