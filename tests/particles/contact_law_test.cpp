// Frictional elastic contact (constitutive/contact_law.hpp): an elastic head-on impact keeps its
// energy, Coulomb sliding dissipates μ·F_n·slip, an oblique frictional impact loses what the
// friction works.
#include "constitutive/contact_law.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>

using namespace ldem;

namespace {

// Two equal spheres (r = 1 mm, glass-like ρ = 2500 kg/m³) meeting at relative speed 2 m/s,
// integrated with velocity Verlet (the central-difference scheme of the solver).  Returns the
// kinetic energy after separation over the one before.
struct ImpactResult {
  double energy_ratio;
  double dissipated_over_initial;
  double closure_over_initial;  // |T_0 − T_end − D| / T_0
};

ImpactResult impact(const ContactLaw& law, double dt, double tangential_speed) {
  const double r = 1e-3, m = 2500.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  // Particle 1 at rest at the origin, particle 2 approaching along −x with a tangential (y)
  // velocity; point masses (no rotation), so the tangential slip is the relative y motion.
  double x[2] = {0.0, 2.0 * r + 1e-6}, y[2] = {0.0, 0.0};
  double vx[2] = {0.0, -2.0}, vy[2] = {0.0, tangential_speed};
  std::array<double, 3> spring{};
  double dissipated = 0.0;
  auto kinetic = [&] {
    return 0.5 * m * (vx[0] * vx[0] + vy[0] * vy[0] + vx[1] * vx[1] + vy[1] * vy[1]);
  };
  const double t0 = kinetic();
  double fx = 0.0, fy = 0.0;  // force on particle 2
  bool touched = false;
  for (int step = 0; step < 10000000; ++step) {
    // Drift-kick: x_{n+1} = x_n + dt v_{n+1/2}; forces at x_{n+1}; v_{n+3/2}.
    double old_x[2] = {x[0], x[1]}, old_y[2] = {y[0], y[1]};
    for (int k = 0; k < 2; ++k) {
      x[k] += dt * vx[k];
      y[k] += dt * vy[k];
    }
    const double dx = x[1] - x[0], dy = y[1] - y[0];
    const double d = std::hypot(dx, dy);
    const double overlap = 2.0 * r - d;
    fx = fy = 0.0;
    if (overlap > 0.0) {
      touched = true;
      const std::array<double, 3> n = {dx / d, dy / d, 0.0};
      const double fn = law.normal_force(overlap);
      // Tangential increment of 2 relative to 1 this step, in the current tangent plane.
      const double ddx = (x[1] - old_x[1]) - (x[0] - old_x[0]);
      const double ddy = (y[1] - old_y[1]) - (y[0] - old_y[0]);
      const double along = ddx * n[0] + ddy * n[1];
      spring = rotate_spring(spring, n);
      const auto t = law.tangential(spring, {ddx - along * n[0], ddy - along * n[1], 0.0}, fn);
      spring = t.spring;
      dissipated += t.dissipated;
      fx = fn * n[0] + t.force[0];
      fy = fn * n[1] + t.force[1];
    } else {
      spring = {0.0, 0.0, 0.0};
      if (touched) break;
    }
    vx[1] += dt * fx / m;
    vy[1] += dt * fy / m;
    vx[0] -= dt * fx / m;
    vy[0] -= dt * fy / m;
  }
  REQUIRE(touched);
  const double t_end = kinetic();
  return {t_end / t0, dissipated / t0, std::abs(t0 - t_end - dissipated) / t0};
}

}  // namespace

TEST_CASE("an elastic head-on impact conserves kinetic energy (linear and Hertz)",
          "[particles][contact]") {
  const double r = 1e-3, m = 2500.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  ContactLaw linear;
  linear.normal_stiffness = 1e6;
  linear.tangential_stiffness = 1e6;
  linear.friction_coefficient = 0.5;
  // Contact time of the linear law: π·√(m_red/k), m_red = m/2.
  const double contact_time = std::numbers::pi * std::sqrt(0.5 * m / 1e6);
  const ContactLaw hertz = hertz_contact(70e9, 0.22, r, 70e9, 0.22, r, 1e6, 0.5);
  const ContactLaw* const laws[] = {&linear, &hertz};
  for (const ContactLaw* law : laws) {
    // Hertz at 2 m/s is stiffer (contact ~2 µs); take the steps from the linear contact time and
    // refine: velocity Verlet has an O(Δt²) energy error that must shrink ~4× per halving.
    const double dt_coarse = (law == &linear ? contact_time : 2e-6) / 100.0;
    const ImpactResult coarse = impact(*law, dt_coarse, 0.0);
    const ImpactResult fine = impact(*law, dt_coarse / 2.0, 0.0);
    const double e_coarse = std::abs(coarse.energy_ratio - 1.0),
                 e_fine = std::abs(fine.energy_ratio - 1.0);
    INFO((law == &linear ? "linear" : "Hertz") << ": |T_end/T_0 - 1| = " << e_coarse << " at "
                                               << dt_coarse << " s, " << e_fine << " at half");
    std::printf("%s impact: |T_end/T_0 - 1| = %.3g at dt = %.3g s, %.3g at dt/2\n",
                law == &linear ? "linear" : "Hertz", e_coarse, dt_coarse, e_fine);
    // 100 and 200 steps per contact: measured 2e-7 at the finer step; 1e-5 leaves 50× room yet
    // is 100× below (ωΔt)² ≈ 1e-3, the error of a contact force or energy that is off by O(Δt).
    CHECK(e_fine <= 1e-5);
    CHECK(coarse.dissipated_over_initial == 0.0);  // head on: no slip
    // Second order: at least 2.5× smaller at half the step, unless already at round-off.
    CHECK((e_fine <= e_coarse / 2.5 || e_fine <= 1e-12));
  }
}

TEST_CASE("Coulomb sliding dissipates mu*F_n*slip exactly and the spring stores the rest",
          "[particles][contact]") {
  ContactLaw law;
  law.normal_stiffness = 1e6;
  law.tangential_stiffness = 2e5;
  law.friction_coefficient = 0.4;
  const double fn = 10.0, limit = 0.4 * fn;               // μ F_n = 4 N
  const double stick = limit / law.tangential_stiffness;  // 2e-5 m of elastic travel
  std::array<double, 3> spring{};
  double dissipated = 0.0, slip = 0.0, work = 0.0;
  const double du = 1e-6, direction[3] = {0.6, 0.0, 0.8};
  // Forward 100 µm, then back 100 µm: stick, slide, unload elastically 2·stick, slide back.
  for (int step = 0; step < 200; ++step) {
    const double sign = step < 100 ? 1.0 : -1.0;
    const std::array<double, 3> inc = {sign * du * direction[0], 0.0, sign * du * direction[2]};
    const std::array<double, 3> force_before = {-law.tangential_stiffness * spring[0], 0.0,
                                                -law.tangential_stiffness * spring[2]};
    const TangentialResponse r = law.tangential(spring, inc, fn);
    // Work done by whatever drives the slip against the contact force, trapezoidal: exact here
    // because the stick/slide switches fall on step boundaries (20 µm and 40 µm of elastic travel
    // are whole numbers of 1 µm steps), so the force is linear within every step.
    work -=
        0.5 * ((force_before[0] + r.force[0]) * inc[0] + (force_before[2] + r.force[2]) * inc[2]);
    dissipated += r.dissipated;
    slip += r.slip;
    spring = r.spring;
    CHECK(std::hypot(r.force[0], r.force[1], r.force[2]) <= limit * (1.0 + 1e-14));
  }
  // Expected slip: forward 100 − 20 µm, back: 40 µm of elastic reversal, 60 µm of slip.
  CHECK(slip == Approx(80e-6 + 60e-6).epsilon(1e-12));
  // μ F_n·slip, summed exactly (each sliding step returns limit·(its slip)).
  CHECK(dissipated == Approx(limit * (80e-6 + 60e-6)).epsilon(1e-12));
  // Ends on the friction cone, pointing back: stores ½ (μF_n)²/k_t.
  CHECK(0.5 * law.tangential_stiffness * (spring[0] * spring[0] + spring[2] * spring[2]) ==
        Approx(0.5 * limit * stick).epsilon(1e-12));
  // First law on the path: the driver's work (stick 20 µm, slide 80, unload and reload 40, slide
  // 60: 4e-5 + 3.2e-4 − 4e-5 + 4e-5 + 2.4e-4 = 6e-4 J) = spring energy + dissipation.
  CHECK(work == Approx(6e-4).epsilon(1e-10));
  CHECK(work == Approx(dissipated + 0.5 * limit * stick).epsilon(1e-10));
  // A normal force that drops to zero frees the spring: what it stored is dissipated (the
  // interface slides back under a falling friction force).
  const double stored =
      0.5 * law.tangential_stiffness * (spring[0] * spring[0] + spring[2] * spring[2]);
  const TangentialResponse freed = law.tangential(spring, {0, 0, 0}, 0.0);
  CHECK(freed.energy == 0.0);
  CHECK(freed.dissipated == Approx(stored).epsilon(1e-12));
  CHECK(freed.slip == Approx(stick).epsilon(1e-12));
}

TEST_CASE("an oblique impact with friction loses exactly what friction dissipates",
          "[particles][contact]") {
  ContactLaw law;
  law.normal_stiffness = 1e6;
  law.tangential_stiffness = 1e6;
  law.friction_coefficient = 0.3;
  const double r = 1e-3, m = 2500.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double contact_time = std::numbers::pi * std::sqrt(0.5 * m / 1e6);
  // Tangential speed 3 m/s ≫ 2μ·v_n = 1.2 m/s: sliding throughout.  Then the tangential impulse
  // is μ times the normal one, 2·m_red·v_n, so the relative tangential speed drops by 2μv_n and
  // the loss is ½ m_red (v_t² − (v_t − 2μ v_n)²), m_red = m/2, over T_0 = ½ m (v_n² + v_t²)
  // (particle 1 starts at rest, so half of T_0 is centre-of-mass motion friction cannot touch).
  const double vn = 2.0, vt = 3.0, mu = 0.3;
  const double expected_loss =
      0.5 * (vt * vt - (vt - 2.0 * mu * vn) * (vt - 2.0 * mu * vn)) / (vn * vn + vt * vt);
  const ImpactResult res = impact(law, contact_time / 400.0, vt);
  INFO("loss " << 1.0 - res.energy_ratio << ", expected " << expected_loss
               << ", friction dissipation " << res.dissipated_over_initial);
  std::printf(
      "oblique frictional impact: loss %.5f of T_0 (rigid-sliding estimate %.5f), friction "
      "work %.5f, closure error %.3g\n",
      1.0 - res.energy_ratio, expected_loss, res.dissipated_over_initial, res.closure_over_initial);
  // The rigid-sliding estimate ignores the spring's stick phase at first touch and the O(Δt)
  // step at entry and exit: 2% of the loss covers both at 400 steps per contact.
  CHECK(1.0 - res.energy_ratio == Approx(expected_loss).epsilon(0.02));
  // First law: the kinetic energy lost is the friction work (+ O(Δt²) of the scheme, and the
  // spring energy left when the contact opens is zero since F_n → 0 frees the spring).
  CHECK(res.closure_over_initial <= 2e-3);
}
