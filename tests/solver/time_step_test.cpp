// The critical time step's power iteration runs in parallel (solver/time_step.cpp) in the order of
// the serial loop: these tests hold it to the serial iteration bit for bit, at several thread
// counts and with each of the product's code paths forced (SSE2, AVX), on networks
// that exercise every part (chunks of slabs and the terms deferred across their boundaries, mirror
// bars, jittered geometry, graded stiffness, a network below the parallel size).
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "lattice/cubic_lattice.hpp"
#include "solver/lanes.hpp"
#include "solver/serial_time_step.hpp"
#include "solver/time_step.hpp"
#include "tests/test_models.hpp"

using namespace ldem;

namespace {

// The product's code paths this CPU runs: SSE2 and, with AVX, the AVX code (which AVX-512 runs
// too: one bar is 4 lanes).
std::vector<LaneSet> product_paths() {
  std::vector<LaneSet> sets{LaneSet::sse2};
#if defined(__x86_64__) || defined(__i386__)
  if (__builtin_cpu_supports("avx")) sets.push_back(LaneSet::avx);
#endif
  return sets;
}

void check_same_bits(const Network& net, double damping) {
  const CriticalStep ref = reference::serial_critical_time_step(net, damping);
  const int saved = omp_get_max_threads();
  for (LaneSet lanes : product_paths()) {
    // Every thread count on the widest path (a run's on this CPU); one and three on the others
    // (one pass; chunks with deferred terms).
    const std::vector<int> counts =
        lanes == product_paths().back() ? std::vector<int>{1, 2, 3, 5} : std::vector<int>{1, 3};
    for (int threads : counts) {
      omp_set_num_threads(threads);
      const CriticalStep cs = critical_time_step(net, damping, 2000, 1e-8, lanes);
      INFO("lane set " << static_cast<int>(lanes) << ", threads " << threads);
      CHECK(cs.iterations == ref.iterations);
      CHECK(cs.omega_max == ref.omega_max);  // bit for bit, not approximately
      CHECK(cs.time_step == ref.time_step);
    }
  }
  omp_set_num_threads(saved);
}

}  // namespace

TEST_CASE("critical time step: parallel power iteration = serial one, bit for bit", "[solver]") {
  // 30 × 12 × 8 modules: 40,000 bars in 29 slabs, above the size at which it runs in parallel.
  SECTION("box with mirror planes and jittered nodes") {
    LatticeSpec spec = test::box(30, 12, 8);
    spec.symmetry = {{0, 0}, {1, 1}, {2, 0}};
    MaterialSpec mat = test::pmma();
    mat.position_jitter = 0.05;
    mat.jitter_seed = 7;
    const LatticeModel m = build_cubic_lattice(spec, mat);
    REQUIRE(m.network.bars.size() > 30000);
    REQUIRE(m.mirror_bars > 0);
    REQUIRE(m.network.bars.slab_count() >= 3);
    check_same_bits(m.network, 0.0);
  }
  SECTION("graded stiffness, damped, slabs along y, an odd slab count") {
    LatticeSpec spec = test::box(9, 32, 9);
    MaterialSpec mat = test::pmma();
    mat.young_modulus.kind = FieldSpec::Kind::linear;
    mat.young_modulus.axis = 1;
    mat.young_modulus.value_from = 1e9;
    mat.young_modulus.value_to = 6e9;
    mat.young_modulus.start = 0.0;
    mat.young_modulus.end = 32 * 5e-5;
    const LatticeModel m = build_cubic_lattice(spec, mat);
    REQUIRE(m.network.bars.slab_count() % 2 == 1);
    check_same_bits(m.network, 3e5);
  }
  SECTION("a network below the parallel size (one thread, one pass), mirror planes, jitter") {
    LatticeSpec spec = test::box(7, 5, 4);
    spec.symmetry = {{2, 0}};
    MaterialSpec mat = test::pmma();
    mat.position_jitter = 0.1;
    mat.jitter_seed = 3;
    const LatticeModel m = build_cubic_lattice(spec, mat);
    REQUIRE(m.network.bars.size() < 20000);  // kParallelBars (time_step.cpp)
    REQUIRE(m.mirror_bars > 0);
    check_same_bits(m.network, 1e5);
  }
}
