#pragma once
// Neighbour search and bonds: pairs of particles whose gap g = |c_i − c_j| − r_i − r_j is at
// most tolerance·min(r_i, r_j) (overlapping pairs included), found with a cell grid of side
// 2·R_max·(1 + tolerance) — every such pair lies in the 3×3×3 block of cells around a particle.
#include <cstdint>
#include <utility>
#include <vector>

#include "packing.hpp"

namespace ldem {

struct ParticlePair {
  std::uint32_t i, j;  // i < j
  double gap;          // |c_i − c_j| − r_i − r_j [m]
};

// Every pair with gap ≤ relative_tolerance·min(r_i, r_j), sorted by (i, j).  Deterministic.
std::vector<ParticlePair> find_close_pairs(const Packing& packing, double relative_tolerance);

}  // namespace ldem
