// Rocha's bilinear law (rocha_bilinear.hpp) beyond the conformance every registered law passes
// (law_conformance_test.cpp): its calibration from material properties (bar_calibration.hpp,
// nayfeh_hefzy.hpp) against Table 1 of Kosteski et al. (docs/theory.md §2), Petersson's
// bilinear softening and compressive failure.
#include "constitutive/rocha_bilinear.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "constitutive/bar_calibration.hpp"
#include "constitutive/law_registry.hpp"
#include "constitutive/nayfeh_hefzy.hpp"

using ldem::RochaBilinear;

namespace {
constexpr double kRestLength = 5e-5;  // L0 [m]: the module size of Kosteski et al.
}  // namespace

// ---- calibration: Kosteski et al. Table 1 (PMMA) -------------------------------------------

namespace {

struct SeedTable1 {
  double young = 3.24e9;           // E [Pa]
  double poisson = 0.25;           // ν of the lattice
  double fracture_energy = 352.3;  // G_f [J/m²]
  double spacing = 5e-5;           // Lc [m]
  double peak_strain = 0.025;      // ε_p
};

ldem::BarMaterial table1_material() {
  const SeedTable1 t;
  ldem::BarMaterial m;
  m.young_modulus = t.young;
  m.poisson_ratio = t.poisson;
  m.fracture_energy = t.fracture_energy;
  m.peak_strain = t.peak_strain;
  return m;
}

ldem::BarGeometry longitudinal_bar(const ldem::NayfehHefzy& module, const SeedTable1& t) {
  const double ea = module.longitudinal_factor() * t.young * t.spacing * t.spacing;
  return {ea, t.spacing, ldem::fracture_area_coefficient() * t.spacing * t.spacing};
}

ldem::BarGeometry diagonal_bar(const ldem::NayfehHefzy& module, const SeedTable1& t) {
  const double ea_l = module.longitudinal_factor() * t.young * t.spacing * t.spacing;
  const double ea_d = module.diagonal_factor() * t.young * t.spacing * t.spacing;
  return {ea_d, std::sqrt(3.0) / 2.0 * t.spacing,
          ea_d / ea_l * ldem::fracture_area_coefficient() * t.spacing * t.spacing};
}

}  // namespace

TEST_CASE("Nayfeh-Hefzy constants at nu = 0.25 are phi = 0.4 and delta = 1.125",
          "[constitutive][calibration]") {
  const auto module = ldem::NayfehHefzy::from_poisson(0.25);
  // δ = 2.25/2 and φ = 18/45 are a few roundings from exact: 1e-15 relative.
  CHECK(module.delta == Approx(1.125).epsilon(1e-15));
  CHECK(module.phi == Approx(0.4).epsilon(1e-15));
  // At ν = 0.25 the lattice is isotropic: C44 = E/(2(1 + ν)) = 0.4·E.  (C44 = (8δ/9)·φ·E.)
  CHECK(module.c44_factor() == Approx(1.0 / (2.0 * 1.25)).epsilon(1e-15));
}

TEST_CASE("fracture areas of the crack-plane bars of one module add up to Lc^2 at nu = 0.25",
          "[constitutive][calibration]") {
  const SeedTable1 t;
  const auto module = ldem::NayfehHefzy::from_poisson(t.poisson);
  const double edge = longitudinal_bar(module, t).fracture_area;
  const double centre = edge;
  const double diagonal = diagonal_bar(module, t).fracture_area;
  // c_A·(2 + 4·2δ/√3) = c_A·(2 + 3√3) = 1 in exact arithmetic; ~10 roundings: 1e-14 relative.
  CHECK(edge + centre + 4.0 * diagonal == Approx(t.spacing * t.spacing).epsilon(1e-14));
  // The sheet quotes c_A ≈ 0.1390: held to half a unit of its last digit.
  CHECK(ldem::fracture_area_coefficient() == Approx(0.1390).margin(5e-5));
}

TEST_CASE("Kosteski et al. Table 1 gives k_r = 2.4176 for longitudinal bars and 2.79 for diagonals",
          "[constitutive][calibration]") {
  const SeedTable1 t;
  const auto module = ldem::NayfehHefzy::from_poisson(t.poisson);
  const auto material = table1_material();
  const auto longitudinal = ldem::calibrate_bar(material, longitudinal_bar(module, t));
  const auto diagonal = ldem::calibrate_bar(material, diagonal_bar(module, t));
  const double kr_l = ldem::ultimate_ratio(longitudinal);
  const double kr_d = ldem::ultimate_ratio(diagonal);
  INFO("k_r longitudinal = " << kr_l << ", diagonal = " << kr_d);
  // The sheet quotes 4 decimals (2.4176) and 2 decimals (2.79): half a unit of the last digit,
  // with some slack, is what those figures can be held to.
  CHECK(kr_l == Approx(2.4176).margin(5e-4));
  CHECK(kr_d == Approx(2.79).margin(0.01));
  // EA_d/EA_l cancels between rigidity and area: k_r ∝ 1/L, so the ratio is exactly 2/√3.
  CHECK(kr_d == Approx(kr_l * 2.0 / std::sqrt(3.0)).epsilon(1e-14));
  CHECK(longitudinal.peak_strain == 0.025);
  CHECK(longitudinal.stiffness == Approx(0.4 * t.young * t.spacing * t.spacing).epsilon(1e-15));
  CHECK(longitudinal.ultimate_strain == Approx(0.06).margin(5e-3));  // sheet: ε_r ≈ 0.06
  // The registry's conformance samples are these very bars.
  const auto samples = ldem::sample_laws("rocha_bilinear");
  REQUIRE(samples.size() >= 2);
  CHECK(samples[0].bar.ultimate_strain == longitudinal.ultimate_strain);
  CHECK(samples[1].bar.ultimate_strain == diagonal.ultimate_strain);
}

TEST_CASE("calibrated bars dissipate G_f A_f: EA eps_p eps_r L / 2 = G_f A_f",
          "[constitutive][calibration]") {
  const SeedTable1 t;
  const auto module = ldem::NayfehHefzy::from_poisson(t.poisson);
  const auto material = table1_material();
  for (const auto& geometry : {longitudinal_bar(module, t), diagonal_bar(module, t)}) {
    const auto law = ldem::calibrate_bar(material, geometry);
    INFO("EA = " << geometry.rigidity << ", L = " << geometry.rest_length);
    // Round-off only: ~10 multiplications and divisions, 1e-14 relative.
    CHECK(0.5 * law.stiffness * law.peak_strain * law.ultimate_strain * geometry.rest_length ==
          Approx(t.fracture_energy * geometry.fracture_area).epsilon(1e-14));
    CHECK(law.fracture_work(geometry.rest_length) ==
          Approx(t.fracture_energy * geometry.fracture_area).epsilon(1e-14));
  }
}

TEST_CASE("softening is fixed by eps_r then by k_r then by the energy equality",
          "[constitutive][calibration]") {
  const SeedTable1 t;
  const auto geometry = longitudinal_bar(ldem::NayfehHefzy::from_poisson(t.poisson), t);
  auto material = table1_material();
  // ε_p from the failure factor: R_f·√(G_f/((1 − ν²)E)); R_f chosen to give back 0.025.
  material.peak_strain = 0.0;
  material.failure_factor = 0.025 / std::sqrt(t.fracture_energy / (0.9375 * t.young));
  CHECK(ldem::calibrate_bar(material, geometry).peak_strain == Approx(0.025).epsilon(1e-14));
  material.ultimate_ratio = 3.0;
  CHECK(ldem::calibrate_bar(material, geometry).ultimate_strain == Approx(0.075).epsilon(1e-14));
  material.ultimate_strain = 0.06;  // wins over k_r (Kosteski et al. case 2: fixed ε_r = 0.06)
  CHECK(ldem::calibrate_bar(material, geometry).ultimate_strain == 0.06);
}

TEST_CASE("bilinear softening: continuous envelope, kept fracture energy, consistent dissipation",
          "[constitutive][rocha]") {
  // Petersson's kink (ψ = 1/3 at r = 2/9 of the softening range) on a bar whose linear law ends
  // at k_r = 4: the extended ultimate strain keeps ½·EA·ε_p·ε_r,linear·L0.
  const double ea = 2.0e5, ep = 1e-4, er_linear = 4e-4, l0 = 0.01;
  const double r = 2.0 / 9.0, psi = 1.0 / 3.0;
  ldem::RochaBilinear law{ea, ep, ldem::bilinear_ultimate_strain(ep, er_linear, r, psi), r, psi};
  const ldem::RochaBilinear linear{ea, ep, er_linear};
  CHECK(law.fracture_work(l0) == Approx(linear.fracture_work(l0)).epsilon(1e-14));
  // Petersson: w_c = 3.6·G_f/f_t against 2·G_f/f_t for the linear law, i.e. a softening range
  // 1.8 times longer.
  CHECK((law.ultimate_strain - ep) / (er_linear - ep) == Approx(1.8).epsilon(1e-12));
  const double ek = law.kink_strain();
  CHECK(law.envelope_force(ek) == Approx(psi * ea * ep).epsilon(1e-12));
  // Continuity around the kink and the peak (no jump larger than the slope times the step).
  const double h = 1e-12;
  CHECK(std::abs(law.envelope_force(ek + h) - law.envelope_force(ek - h)) < 1e-3);
  CHECK(std::abs(law.envelope_force(ep + h) - law.envelope_force(ep - h)) < 1e-3);
  CHECK(law.envelope_force(law.ultimate_strain) == 0.0);
  // dissipated_energy = ∫ envelope − secant triangle, against a midpoint-rule integral
  // (1e5 intervals: error ~1e-10 relative, far below the 1e-7 asked).
  for (double emax :
       {0.5 * (ep + ek), ek, 0.5 * (ek + law.ultimate_strain), 2 * law.ultimate_strain}) {
    const double e = std::min(emax, law.ultimate_strain);
    const int n = 100000;
    double work = 0.0;
    for (int i = 0; i < n; ++i) {
      const double s = (i + 0.5) * e / n;
      work += law.envelope_force(s) * e / n;
    }
    const double expected = (work - 0.5 * law.envelope_force(e) * e) * l0;
    CHECK(law.dissipated_energy(emax, l0) == Approx(expected).epsilon(1e-7));
  }
  CHECK(law.dissipated_energy(law.ultimate_strain, l0) ==
        Approx(linear.fracture_work(l0)).epsilon(1e-12));
  // The default shape is the linear law, bit for bit.
  const ldem::RochaBilinear plain{ea, ep, er_linear, 1.0, 0.0};
  for (double s : {0.5 * ep, 1.5 * ep, 3.0 * ep}) {
    CHECK(plain.envelope_force(s) == linear.envelope_force(s));
    CHECK(plain.dissipated_energy(s, l0) == linear.dissipated_energy(s, l0));
  }
}

// ---- compressive failure (RochaBilinear with ε_pc, ε_rc; off by default) -------------------

TEST_CASE("without compressive failure the three-argument law is the two-argument one",
          "[constitutive][compression]") {
  // Default ε_pc = −∞: the same force and energies for every strain path, bit for bit.
  const RochaBilinear law{2.0e6, 1e-4, 3e-3};
  REQUIRE_FALSE(law.crushes());
  double emax2 = 0.0, emax3 = 0.0, emin3 = 0.0;
  const double path[] = {-5e-3, 2e-4, -1.0, 1e-3, -2e-3, 4e-3, -7e-4, 0.0};
  for (const double e : path) {
    const double f2 = law.force(e, emax2);
    const double f3 = law.force(e, emax3, emin3);
    CHECK(f2 == f3);
    CHECK(emax2 == emax3);
    CHECK(law.stored_energy(e, emax2, kRestLength) ==
          law.stored_energy(e, emax3, emin3, kRestLength));
    CHECK(law.dissipated_energy(emax2, kRestLength) ==
          law.dissipated_energy(emax3, emin3, kRestLength));
  }
}

TEST_CASE("a bar crushed in compression dissipates exactly its crushing energy",
          "[constitutive][compression]") {
  // c = f_c/f_t = 10, g = G_c/G_f = 40: ε_pc = −1e-3, ε_rc = −(g/c)·ε_r = −1.2e-2, and crushing
  // dissipates ½·EA·ε_pc·ε_rc·L0 = g·(½·EA·ε_p·ε_r·L0).  The path goes to crushing with tension
  // and compression reversals on the way; the work ∫F dl is integrated by the trapezoidal rule on
  // 1e-6 strain increments, exact on every linear piece; an increment that straddles a kink (the
  // peaks, a reloading point, the switch of secant at ε = 0) is off by at most ½·EA·Δε²·L0 =
  // 2.5e-11 J = 1e-7 of the crushing energy, and the path has fewer than ten: 1e-6 relative.
  RochaBilinear law{1.0e6, 1e-4, 3e-3};
  ldem::set_compressive_failure(law, 10.0, 40.0);
  REQUIRE(law.compressive_peak_strain == Approx(-1e-3).epsilon(1e-14));
  REQUIRE(law.compressive_ultimate_strain == Approx(-1.2e-2).epsilon(1e-14));
  const double crush = law.crushing_work(kRestLength);
  CHECK(crush == Approx(40.0 * law.fracture_work(kRestLength)).epsilon(1e-14));
  const double targets[] = {-2e-3, 5e-5, -6e-3, 2e-3, -4e-3, -1.5e-2, 3e-4, 0.0};
  double emax = 0.0, emin = 0.0, e = 0.0, f = 0.0, work = 0.0;
  const double de = 1e-6;
  double worst = 0.0;
  for (const double target : targets) {
    const int n = static_cast<int>(std::lround(std::abs(target - e) / de));
    const double e0 = e;
    for (int i = 1; i <= n; ++i) {
      const double next = e0 + (target - e0) * i / n;
      const double fn = law.force(next, emax, emin);
      work += 0.5 * (f + fn) * (next - e) * kRestLength;
      e = next;
      f = fn;
      const double closure = work - law.stored_energy(e, emax, emin, kRestLength) -
                             law.dissipated_energy(emax, emin, kRestLength);
      worst = std::max(worst, std::abs(closure));
    }
  }
  CHECK(law.crushed(emin));
  CHECK(worst < 1e-6 * crush);
  // Back at zero strain: everything spent is the crushing energy plus the tension part reached.
  const double tension = law.dissipated_energy(emax, kRestLength);
  CHECK(law.compressive_dissipated_energy(emin, kRestLength) == Approx(crush).epsilon(1e-12));
  CHECK(work == Approx(crush + tension).epsilon(1e-6));
  // A crushed bar carries no compression; its tensile branch is its own history's (ε_max = 2e-3).
  double a = emax, b = emin;
  CHECK(law.force(-1e-3, a, b) == 0.0);
  CHECK(law.force(1e-3, a, b) == Approx(1e-3 * law.envelope_force(2e-3) / 2e-3).epsilon(1e-14));
}

TEST_CASE("compressive unloading follows the secant and a closed crack carries compression",
          "[constitutive][compression]") {
  RochaBilinear law{1.0e6, 1e-4, 3e-3};
  ldem::set_compressive_failure(law, 10.0, 40.0);
  double emax = 0.0, emin = 0.0;
  // Broken in tension first: compression is still elastic up to ε_pc.
  (void)law.force(5e-3, emax, emin);
  CHECK(law.broken(emax));
  CHECK(law.force(-5e-4, emax, emin) == Approx(-500.0).epsilon(1e-14));
  // Softened in compression to ε_min = −5e-3: the secant from the envelope point.
  const double f_env = law.compressive_envelope_force(-5e-3);
  CHECK(f_env == Approx(1e6 * -1e-3 * (-1.2e-2 + 5e-3) / (-1.2e-2 + 1e-3)).epsilon(1e-14));
  CHECK(law.force(-5e-3, emax, emin) == Approx(f_env).epsilon(1e-14));
  CHECK(law.force(-2e-3, emax, emin) == Approx(f_env * 0.4).epsilon(1e-14));
  CHECK(emin == -5e-3);
  CHECK(law.compressive_integrity(emin) == Approx(f_env / (1e6 * -5e-3)).epsilon(1e-14));
}
