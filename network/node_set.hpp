#pragma once
// Named node sets selected geometrically on the reference configuration, for boundary
// conditions and for measuring reactions and displacements.  Generic over any network.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "network.hpp"

namespace ldem {

struct NodeSetSpec {
  enum class Kind { all, face, box, point, list };
  std::string name;
  Kind kind = Kind::all;
  int axis = 0;  // face: normal axis (0 = x, 1 = y, 2 = z)
  int side = 0;  // face: 0 = min face, 1 = max face of the network's bounding box
  std::array<double, 3> min{}, max{};  // box (inclusive, with a tolerance of 1e-6·spacing)
  std::array<double, 3> point{};       // point: the node nearest to it
  std::vector<std::uint32_t> nodes;    // list: given explicitly (e.g. a cut-out's rim)
};

// Sorted node indices; may be empty (the caller reports an empty set as an input error).
// With `radius` (particles: one per node), a face selects the particles whose surface touches
// the bounding box of all particle surfaces on that side (within 1e-6 of the particle's radius:
// the packing generator leaves wall-tangent particles 1e-12·r from the wall); box and point
// select by centre as for lattice nodes.
std::vector<std::uint32_t> select_nodes(const Network& net, const NodeSetSpec& spec,
                                        const std::vector<double>* radius = nullptr);

}  // namespace ldem
