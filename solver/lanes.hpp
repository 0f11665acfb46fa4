#pragma once
// Lane vectors of 2 (SSE2), 4 (AVX) or 8 (AVX-512F) doubles for the loops that handle several
// bonds, particles or bars at once (the particle bond loop, the rotation update, the bar lanes
// of bar_lanes.hpp, the critical step's product in time_step.cpp): element-wise arithmetic on them
// is the scalar arithmetic per lane, so each lane gives the scalar result bit for bit (the build
// contracts no multiply-add).  The lane set is chosen at run time (lane_set).
#include <cmath>

#include "../constitutive/parallel_bond.hpp"

namespace ldem {

using Lanes2 = double __attribute__((vector_size(16)));
using Lanes4 = double __attribute__((vector_size(32)));
using Lanes8 = double __attribute__((vector_size(64)));
template <class L>
struct LaneTraits;
template <>
struct LaneTraits<Lanes2> {
  static constexpr int count = 2;
};
template <>
struct LaneTraits<Lanes4> {
  static constexpr int count = 4;
};
template <>
struct LaneTraits<Lanes8> {
  static constexpr int count = 8;
};
// The lanes {f(0), f(1), …}.
template <class L, class F>
[[gnu::always_inline]] inline L make_lanes(F f) {
  if constexpr (LaneTraits<L>::count == 8) {
    return L{f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7)};
  } else if constexpr (LaneTraits<L>::count == 4) {
    return L{f(0), f(1), f(2), f(3)};
  } else {
    return L{f(0), f(1)};
  }
}
// LaneMath (parallel_bond.hpp) per lane: √ per lane.  (The bond loop's lanes need no |x| or axis
// choice: normal_to runs only on the rest directions, per bond, once.)
template <class L>
struct VectorLaneMath {
  [[gnu::always_inline]] static L sqrt(L x) {
    return make_lanes<L>([&](int l) { return std::sqrt(x[l]); });
  }
};
template <>
struct LaneMath<Lanes2> : VectorLaneMath<Lanes2> {};
template <>
struct LaneMath<Lanes4> : VectorLaneMath<Lanes4> {};
template <>
struct LaneMath<Lanes8> : VectorLaneMath<Lanes8> {};

enum class LaneSet { sse2, avx, avx512 };
// The widest lane set the CPU runs, or the one the environment variable LDEM_LANES names
// (sse2, avx, avx512), taken once: the results are the same bits whichever runs, and
// tests/app/cli_test.cpp checks that by running each.  Throws std::invalid_argument naming
// LDEM_LANES for a value that is no lane set of this CPU.
LaneSet lane_set();
// lane_set() for its check alone: the Simulation constructor calls it, so a bad value stops
// every run, lattice or particles, before any step.
void check_lane_override();

}  // namespace ldem
