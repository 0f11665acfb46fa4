#pragma once
// The tests' model builders: the sample lattice blocks (lattice/sample_blocks.hpp), which the
// benchmarks use too.
#include "../lattice/sample_blocks.hpp"

namespace ldem::test {
using samples::box;
using samples::pmma;
}  // namespace ldem::test
