// build_cubic_lattice fills its bars plane by plane in parallel (lattice/cubic_lattice.cpp) and
// arrange_slabs permutes them in parallel (network/network.cpp): the network must come out the
// same, column for column and bit for bit, whatever the thread count, and equal to the order of
// the serial loops (one thread).
#include <omp.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "lattice/cubic_lattice.hpp"
#include "tests/test_models.hpp"

using namespace ldem;

namespace {

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

LatticeModel build_with(int threads, const LatticeSpec& spec, const MaterialSpec& mat) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  LatticeModel m = build_cubic_lattice(spec, mat);
  omp_set_num_threads(saved);
  return m;
}

std::string error_with(int threads, const LatticeSpec& spec, const MaterialSpec& mat) {
  try {
    (void)build_with(threads, spec, mat);
  } catch (const std::invalid_argument& e) {
    omp_set_num_threads(2);
    return e.what();
  }
  return {};
}

}  // namespace

TEST_CASE("the lattice builds the same network on 1 and 3 threads", "[lattice]") {
  // 24 × 14 × 6 modules (about 25,000 bars: built in parallel) with a hole, a notch, two mirror
  // planes, jittered nodes and compressive failure: every branch of the builder.
  const double lc = 5e-5;
  LatticeSpec spec = test::box(24, 14, 6, lc);
  CutoutSpec hole;
  hole.shape = CutoutSpec::Shape::cylinder;
  hole.name = "hole";
  hole.center = {12 * lc, 7 * lc};
  hole.radius = 3.2 * lc;
  spec.cutouts.push_back(hole);
  NotchSpec notch;
  notch.from = {0.0, 7.5 * lc};
  notch.to = {5.0 * lc, 7.5 * lc};
  spec.notches.push_back(notch);
  spec.symmetry = {{2, 0}, {0, 1}};
  MaterialSpec mat = test::pmma();
  mat.position_jitter = 0.03;
  mat.jitter_seed = 11;
  mat.law_settings = RochaBilinearLaw::Settings{1.0, 0.0, 4.0, 16.0};  // compressive failure

  const LatticeModel one = build_with(1, spec, mat);
  const LatticeModel three = build_with(3, spec, mat);
  const Network& a = one.network;
  const Network& b = three.network;
  REQUIRE(a.bars.size() > 20000);
  REQUIRE(one.notched_bars > 0);
  REQUIRE(one.mirror_bars > 0);
  CHECK(same_bits(a.nodes.x, b.nodes.x));
  CHECK(same_bits(a.nodes.y, b.nodes.y));
  CHECK(same_bits(a.nodes.z, b.nodes.z));
  CHECK(same_bits(a.nodes.mass, b.nodes.mass));
  CHECK(same_bits(a.bars.node_a, b.bars.node_a));
  CHECK(same_bits(a.bars.node_b, b.bars.node_b));
  CHECK(same_bits(a.bars.rest_length, b.bars.rest_length));
  CHECK(same_bits(a.bars.inverse_rest_length, b.bars.inverse_rest_length));
  CHECK(same_bits(a.bars.stiffness, b.bars.stiffness));
  CHECK(same_bits(a.bars.peak_strain, b.bars.peak_strain));
  CHECK(same_bits(a.bars.ultimate_strain, b.bars.ultimate_strain));
  CHECK(same_bits(a.bars.fracture_area, b.bars.fracture_area));
  CHECK(same_bits(a.bars.kind, b.bars.kind));
  CHECK(same_bits(a.bars.slab_begin, b.bars.slab_begin));
  CHECK(same_bits(a.initial_max_strain, b.initial_max_strain));
  CHECK(same_bits(a.mirror_axis, b.mirror_axis));
  CHECK(same_bits(a.mirror_plane, b.mirror_plane));
  CHECK(one.node_sets == three.node_sets);
  CHECK(one.modules == three.modules);
  CHECK(one.notched_bars == three.notched_bars);
  CHECK(one.bars_by_kind == three.bars_by_kind);

  // Within a slab the bars keep the order of the serial loops: edge bars of the corner planes
  // first (by plane), then the centre and diagonal bars of the module layers.
  for (std::size_t s = 0; s < a.bars.slab_count(); ++s) {
    bool seen_module_bar = false;
    for (std::size_t i = a.bars.slab_begin[s]; i < a.bars.slab_begin[s + 1]; ++i) {
      const bool module_bar = a.bars.kind[i] != BarKind::edge;
      if (seen_module_bar && !module_bar) FAIL("slab " << s << ": an edge bar after a module bar");
      seen_module_bar = seen_module_bar || module_bar;
    }
  }
}

TEST_CASE("the builder's refusals are the same on 1 and 3 threads", "[lattice]") {
  // Bars that would snap back (Lc = 2 mm: k_r < 1) are counted across threads; the message gives
  // their number and the worst k_r, which must not depend on how the bars were shared out.
  const LatticeSpec spec = test::box(20, 10, 10, 2e-3);
  const std::string one = error_with(1, spec, test::pmma());
  const std::string three = error_with(3, spec, test::pmma());
  REQUIRE_THAT(one, Catch::Contains("would snap back"));
  CHECK(one == three);
}
