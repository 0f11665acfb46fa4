// The MPI decomposition's plan (solver/decomposition.hpp), without MPI: for the split to give the
// single-process bits, every node must have one owner, every bar touching a rank's nodes must lie
// in the slabs that rank computes, every other node of those slabs must come from its owner as
// halo, and every slab's partials must come from exactly one rank.
#include <catch2/catch.hpp>

#include <algorithm>

#include "../../lattice/cubic_lattice.hpp"
#include "../../solver/decomposition.hpp"
#include "../../solver/simulation.hpp"
#include "../test_models.hpp"

using namespace ldem;

namespace {

// 64 × 8 × 6 modules with a cylindrical hole (irregular bars around it): about 7,000 nodes, four
// node blocks of 2048.
LatticeModel holed_block() {
  LatticeSpec spec = test::box(64, 8, 6);
  CutoutSpec hole;
  hole.shape = CutoutSpec::Shape::cylinder;
  hole.center = {12.0 * spec.spacing, 3.0 * spec.spacing};
  hole.radius = 1.5 * spec.spacing;
  spec.cutouts.push_back(hole);
  return build_cubic_lattice(spec, test::pmma());
}

}  // namespace

TEST_CASE("decomposition: every owned node's bars are computed, halo from the owners",
          "[solver][decomposition]") {
  const LatticeModel model = holed_block();
  const Network& net = model.network;
  const std::size_t n = net.nodes.size();
  REQUIRE(n > 3 * Simulation::kNodeBlock);
  const std::vector<std::uint32_t> gauges{0, 5, static_cast<std::uint32_t>(n - 1)};
  for (int ranks = 1; ranks <= 4; ++ranks) {
    CAPTURE(ranks);
    const Decomposition d = Decomposition::plan(net, Simulation::kNodeBlock, ranks, gauges);
    REQUIRE(d.node_begin.front() == 0);
    REQUIRE(d.node_begin.back() == n);
    std::vector<int> slab_owners(d.slabs, 0);
    for (const auto& owned : d.owned_slabs) {
      for (std::uint32_t s : owned) ++slab_owners[s];
    }
    for (std::size_t s = 0; s < d.slabs; ++s) CHECK(slab_owners[s] == 1);
    for (int r = 0; r < ranks; ++r) {
      const std::size_t q = static_cast<std::size_t>(r);
      CHECK(d.node_begin[q] < d.node_begin[q + 1]);
      std::vector<char> halo(n, 0);
      for (const auto& link : d.receive[q]) {
        CHECK(link.peer != r);
        for (std::uint32_t i : link.nodes) {
          CHECK(d.owner_of_node(i) == link.peer);
          halo[i] = 1;
        }
        // The peer sends exactly these nodes to r.
        bool found = false;
        for (const auto& back : d.send[static_cast<std::size_t>(link.peer)]) {
          if (back.peer == r) found = back.nodes == link.nodes;
        }
        CHECK(found);
      }
      for (std::size_t s = 0; s < d.slabs; ++s) {
        const bool computed = d.slab_lo[q] <= s && s < d.slab_end[q];
        for (std::size_t b = net.bars.slab_begin[s]; b < net.bars.slab_begin[s + 1]; ++b) {
          for (std::uint32_t i : {net.bars.node_a[b], net.bars.node_b[b]}) {
            const bool owned = d.owner_of_node(i) == r;
            if (owned) CHECK(computed);                   // the node's force is complete
            if (computed && !owned) CHECK(halo[i] == 1);  // the bar sees current positions
          }
        }
      }
      for (std::size_t k = d.gauge_begin[q]; k < d.gauge_begin[q + 1]; ++k) {
        CHECK(d.owner_of_node(d.gauge_nodes[k]) == r);
      }
    }
    // Two ranks: the ghost slabs are few (nodes are numbered x-slowest, slabs run along x).
    if (ranks == 2) {
      CHECK(d.computed_bars[0] + d.computed_bars[1] < net.first_mirror_bar() * 11 / 10);
    }
  }
}

TEST_CASE("decomposition: more ranks than node blocks are refused", "[solver][decomposition]") {
  const LatticeModel model = holed_block();
  const std::size_t blocks =
      (model.network.nodes.size() + Simulation::kNodeBlock - 1) / Simulation::kNodeBlock;
  CHECK_NOTHROW(
      Decomposition::plan(model.network, Simulation::kNodeBlock, static_cast<int>(blocks), {}));
  CHECK_THROWS_WITH(
      Decomposition::plan(model.network, Simulation::kNodeBlock, static_cast<int>(blocks) + 1, {}),
      Catch::Contains("at most " + std::to_string(blocks) + " rank(s)"));
}

TEST_CASE("decomposition: mirror bars, each owned node's and all of them on the group's owner",
          "[solver][decomposition]") {
  // Mirror planes across the slab axis (x_min) and along it (y_min, z_max): mirror nodes on one
  // rank and on every rank.
  LatticeSpec spec = test::box(64, 8, 6);
  spec.symmetry = {{0, 0}, {1, 0}, {2, 1}};
  const LatticeModel model = build_cubic_lattice(spec, test::pmma());
  const Network& net = model.network;
  const std::size_t first = net.first_mirror_bar(), bars = net.bars.size();
  REQUIRE(bars > first);
  for (int ranks = 1; ranks <= 4; ++ranks) {
    CAPTURE(ranks);
    const Decomposition d = Decomposition::plan(net, Simulation::kNodeBlock, ranks, {});
    const std::size_t owner = static_cast<std::size_t>(d.mirror_owner);
    // The mirror group is one rank's, which computes every mirror bar in stored order.
    for (std::size_t q = 0; q < d.owned_slabs.size(); ++q) {
      const auto& owned = d.owned_slabs[q];
      const bool has_group = std::find(owned.begin(), owned.end(), d.slabs) != owned.end();
      CHECK(has_group == (q == owner));
    }
    REQUIRE(d.mirror_bars[owner].size() == bars - first);
    for (std::size_t k = 0; k < bars - first; ++k) CHECK(d.mirror_bars[owner][k] == first + k);
    std::size_t owned_mirror = 0;
    for (int r = 0; r < ranks; ++r) {
      const std::size_t q = static_cast<std::size_t>(r);
      const auto& mine = d.mirror_bars[q];
      CHECK(std::is_sorted(mine.begin(), mine.end()));
      std::vector<char> halo(net.nodes.size(), 0);
      for (const auto& link : d.receive[q]) {
        for (std::uint32_t i : link.nodes) halo[i] = 1;
      }
      for (std::size_t b = first; b < bars; ++b) {
        const std::uint32_t node = net.bars.node_a[b];
        const bool listed = std::binary_search(mine.begin(), mine.end(), b);
        const bool owned = d.owner_of_node(node) == r;
        if (owned) {
          CHECK(listed);  // the node's force gets its mirror bars
          ++owned_mirror;
        }
        if (listed && !owned) CHECK(halo[node] == 1);  // the bar sees the current position
        if (!owned && q != owner) CHECK_FALSE(listed);
      }
    }
    CHECK(owned_mirror == bars - first);
    if (ranks >= 2) CHECK(d.mirror_bars[owner == 0 ? 1 : 0].size() < bars - first);
  }
}
