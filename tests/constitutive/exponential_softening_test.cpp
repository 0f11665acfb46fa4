// The exponential softening bar (constitutive/exponential_softening.hpp) beyond the conformance
// every registered law passes (law_conformance_test.cpp): its envelope against the closed form of
// docs/theory.md §2, the cut of the tail and its energy correction, its [material] keys.
#include "constitutive/exponential_softening.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

#include "constitutive/law_registry.hpp"
#include "io/case_spec.hpp"

using ldem::BarHistory;
using ldem::ExponentialSoftening;

namespace {

constexpr double kRestLength = 0.01;  // L0 [m]

// [material] keys given as numbers (the law reads no strings).
class Keys final : public ldem::MaterialKeys {
 public:
  explicit Keys(std::map<std::string, double> values) : values_(std::move(values)) {}
  [[nodiscard]] bool has(std::string_view key) const override {
    return values_.count(std::string(key)) > 0;
  }
  [[nodiscard]] double number(std::string_view key, std::string_view) const override {
    return values_.at(std::string(key));
  }
  [[nodiscard]] std::size_t choice(std::string_view key, const std::vector<std::string_view>&,
                                   std::string_view) const override {
    fail(key, "is not a choice");
  }
  [[noreturn]] void fail(std::string_view key, std::string_view message) const override {
    throw std::invalid_argument(std::string(key) + " " + std::string(message));
  }

 private:
  std::map<std::string, double> values_;
};

}  // namespace

TEST_CASE("exponential softening: envelope, cut at the residual force, work G_f A_f",
          "[constitutive][exponential_softening]") {
  // A bar whose linear law would end at k_r = 4 (½·EA·ε_p·ε_r·L0 = G_f·A_f), cut at ρ = 0.01.
  const double ea = 2.0e5, ep = 1e-4, er_linear = 4e-4, rho = 0.01;
  const ExponentialSoftening::Settings settings{rho};
  const ldem::BarParams p = ExponentialSoftening::calibrate(settings, {ea, ep, er_linear});
  // ε_s = ε_p·(k_r − 1)/(2(1 − ρ)), ε_u = ε_p + ε_s·ln(1/ρ): closed form, round-off only.
  const double es = ep * (4.0 - 1.0) / (2.0 * (1.0 - rho));
  CHECK(p.ultimate_strain == Approx(ep + es * std::log(100.0)).epsilon(1e-14));
  ExponentialSoftening::with_kernel(settings, [&](const auto& kernel) {
    const auto bar = kernel.at(p.stiffness, p.peak_strain, p.ultimate_strain);
    CHECK(bar.softening_strain == Approx(es).epsilon(1e-13));
    // The envelope against F = EA·ε_p·exp(−(ε − ε_p)/ε_s), written out here.
    for (const double t : {0.0, 0.1, 0.5, 1.0, 2.0, 4.0}) {
      const double strain = ep + t * es;
      BarHistory fresh;
      CHECK(bar.force(strain, fresh) == Approx(ea * ep * std::exp(-t)).epsilon(1e-13));
    }
    // Just below the cut the force is ρ·F_p; at and past it, nothing.
    BarHistory below;
    const double before_cut = bar.force(p.ultimate_strain * (1.0 - 1e-12), below);
    CHECK(before_cut == Approx(rho * ea * ep).epsilon(1e-9));
    BarHistory at;
    CHECK(bar.force(p.ultimate_strain, at) == 0.0);
    // The work to failure: elastic triangle + the truncated exponential, (1 − ρ)·EA·ε_p·ε_s, equal
    // to the linear law's ½·EA·ε_p·ε_r·L0 (= G_f·A_f) to round-off.
    const double gf_af = 0.5 * ea * ep * er_linear * kRestLength;
    CHECK(bar.fracture_work(kRestLength) == Approx(gf_af).epsilon(1e-13));
    // Without the correction (ε_s of the infinite tail) the cut would lose ρ of the softening
    // work: the correction is not a round-off matter.
    const double uncorrected =
        (0.5 * ea * ep * ep + (1.0 - rho) * ea * ep * (es * (1.0 - rho))) * kRestLength;
    CHECK(std::abs(uncorrected - gf_af) > 1e-3 * gf_af);
    // Dissipation jumps by the secant energy released at the cut, ½·ρ·F_p·ε_u·L0.
    BarHistory just_before{p.ultimate_strain * (1.0 - 1e-12), 0.0};
    const double jump = bar.dissipated_energy(BarHistory{p.ultimate_strain, 0.0}, kRestLength) -
                        bar.dissipated_energy(just_before, kRestLength);
    CHECK(jump == Approx(0.5 * rho * ea * ep * p.ultimate_strain * kRestLength).epsilon(1e-6));
    // Compression is elastic and the law keeps no ε_min.
    BarHistory broken{2.0 * p.ultimate_strain, 0.0};
    CHECK(bar.force(-3.0 * ep, broken) == ea * (-3.0 * ep));
    CHECK_FALSE(std::decay_t<decltype(kernel)>::kMinStrain);
  });
}

TEST_CASE("exponential softening reads residual_force_ratio and refuses the linear law's keys",
          "[constitutive][exponential_softening]") {
  CHECK(ExponentialSoftening::parse(Keys({})).residual_force_ratio == 0.01);
  CHECK(ExponentialSoftening::parse(Keys({{"residual_force_ratio", 0.05}})).residual_force_ratio ==
        0.05);
  CHECK_THROWS_WITH(ExponentialSoftening::parse(Keys({{"residual_force_ratio", 0.0}})),
                    Catch::Contains("residual_force_ratio is out of range"));
  CHECK_THROWS_WITH(ExponentialSoftening::parse(Keys({{"residual_force_ratio", 0.6}})),
                    Catch::Contains("(0, 0.5]"));
  CHECK_THROWS_WITH(ExponentialSoftening::parse(Keys({{"ultimate_ratio", 3.0}})),
                    Catch::Contains("belongs to law = \"rocha_bilinear\""));
}

TEST_CASE("a case selects the exponential law by material.law and names its bad keys",
          "[constitutive][exponential_softening]") {
  const std::string base = R"(
[case]
name = "exp"
[solver]
end_time = 1e-7
[lattice]
spacing = 5.0e-5
modules = [4, 4, 1]
[material]
law = "exponential_softening"
young_modulus = 3.24e9
density = 1190.0
fracture_energy = 352.3
peak_strain = 0.025
)";
  const auto spec = ldem::parse_case_text(base + "residual_force_ratio = 0.02\n", "exp.toml");
  const auto* s = std::get_if<ExponentialSoftening::Settings>(&spec.material.law_settings);
  REQUIRE(s != nullptr);
  CHECK(s->residual_force_ratio == 0.02);
  const auto error = [&](const std::string& extra) {
    try {
      (void)ldem::parse_case_text(base + extra, "exp.toml");
    } catch (const ldem::CaseError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK_THAT(error("residual_force_ratio = 0.7\n"),
             Catch::Contains("exp.toml") &&
                 Catch::Contains("material.residual_force_ratio = 0.7") &&
                 Catch::Contains("out of range"));
  // A key of the other law names the law it belongs to.
  CHECK_THAT(error("softening = \"bilinear\"\n"),
             Catch::Contains("material.softening") && Catch::Contains("rocha_bilinear"));
}
