#pragma once
// Packings as CSV: a header line `x,y,z,r` (SI: m), then one particle per line.  Lines starting
// with '#' are comments; `# dimension = 2` (written for 2D packings) marks discs in the xy plane.
// Numbers are written with 17 significant digits, so a write/read round trip is exact.
// Bad input throws std::runtime_error naming the file, the line and the column:
//   "specimen.csv:7: column 4 (r): radius must be > 0, got -1".
#include <string>

#include "packing.hpp"

namespace ldem {

void write_packing_csv(const Packing& packing, const std::string& path);
Packing read_packing_csv(const std::string& path);

}  // namespace ldem
