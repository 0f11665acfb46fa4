// Rate-dependent strength and fracture energy (lattice_spec.hpp: DIF = 1 + (ε̇/ε̇_0)^n on ε_p,
// DIF² on G_f), checked bar by bar against the rate-free lattice.
#include <catch2/catch.hpp>
#include <cmath>

#include "../test_models.hpp"

using namespace ldem;

TEST_CASE("nominal strain rate scales bar strength by DIF and fracture energy by DIF^2",
          "[lattice][rate]") {
  const LatticeSpec box = test::box(3, 3, 2);
  for (bool failure_factor : {false, true}) {
    MaterialSpec slow = test::pmma();
    if (failure_factor) {
      slow.peak_strain = FieldSpec::constant_value(0.0);
      slow.failure_factor = FieldSpec::constant_value(0.025 / std::sqrt(352.3 / (0.9375 * 3.24e9)));
    }
    MaterialSpec fast = slow;
    fast.strain_rate = 40.0;
    fast.reference_strain_rate = 10.0;
    fast.rate_exponent = 0.5;
    const double dif = 1.0 + std::sqrt(4.0);  // 3
    CHECK(dynamic_increase_factor(fast) == Approx(dif).epsilon(1e-15));
    CHECK(dynamic_increase_factor(slow) == 1.0);
    const Network a = build_cubic_lattice(box, slow).network;
    const Network b = build_cubic_lattice(box, fast).network;
    REQUIRE(a.bars.size() == b.bars.size());
    for (std::size_t i = 0; i < a.bars.size(); ++i) {
      INFO("bar " << i << (failure_factor ? " (failure factor)" : " (peak strain)"));
      CHECK(b.bars.peak_strain[i] == Approx(dif * a.bars.peak_strain[i]).epsilon(1e-12));
      CHECK(b.bars.stiffness[i] == a.bars.stiffness[i]);
      // G_f·A_f = fracture work: × DIF².
      CHECK(b.bars.law(i).fracture_work(b.bars.rest_length[i]) ==
            Approx(dif * dif * a.bars.law(i).fracture_work(a.bars.rest_length[i])).epsilon(1e-12));
    }
  }
}
