#include "decomposition_info.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "../solver/decomposition.hpp"

namespace ldem {

std::string describe_decomposition(const Model& model, int ranks) {
  std::vector<std::uint32_t> gauges;
  for (const auto& m : model.motions) gauges.insert(gauges.end(), m.nodes.begin(), m.nodes.end());
  for (const auto& f : model.forces) gauges.insert(gauges.end(), f.nodes.begin(), f.nodes.end());
  for (const auto& p : model.probes) gauges.insert(gauges.end(), p.nodes.begin(), p.nodes.end());
  const Network& net = model.network();
  Decomposition d;
  try {
    d = Decomposition::plan(net, Simulation::kNodeBlock, ranks, std::move(gauges));
  } catch (const std::invalid_argument& e) {
    throw CaseError(model.spec.source + ": --ranks " + std::to_string(ranks) + ": " + e.what());
  }
  std::string out = fmt::format(
      "ranks           {} (mpirun -np {}): {} slabs, {} node blocks of {}; every rank holds the "
      "whole network (memory is not divided yet)\n",
      ranks, ranks, d.slabs, d.blocks, d.block_size);
  out += fmt::format("  {:>4}  {:>13}  {:>17}  {:>10}  {:>10}  {:>9}  {:>12}\n", "rank", "slabs",
                     "nodes", "bars", "computed", "halo", "halo B/step");
  std::size_t halo_total = 0, computed_total = 0;
  for (int r = 0; r < ranks; ++r) {
    const std::size_t q = static_cast<std::size_t>(r);
    const std::size_t halo = d.halo_nodes(r);
    halo_total += halo;
    computed_total += d.computed_bars[q];
    out += fmt::format("  {:>4}  {:>13}  {:>17}  {:>10}  {:>10}  {:>9}  {:>12}\n", r,
                       fmt::format("[{}, {})", d.slab_lo[q], d.slab_end[q]),
                       fmt::format("[{}, {})", d.node_begin[q], d.node_begin[q + 1]),
                       d.owned_bars[q], d.computed_bars[q], halo, 24 * halo);
  }
  // Per step: halo positions (3 doubles a node), the gauge nodes' forces (3 doubles, to every
  // other rank) and the node blocks' four partials (to every other rank); the slab partials and
  // the gather of the state to rank 0 only at records and snapshots.
  const double gauge_bytes = 24.0 * static_cast<double>(d.gauge_nodes.size()) * (ranks - 1);
  const double block_bytes = 32.0 * static_cast<double>(d.blocks) * (ranks - 1);
  out += fmt::format(
      "  per step: {} B of halo positions, {:.0f} B of gauge forces ({} gauge nodes), {:.0f} B "
      "of block sums; {} bars computed for {} ({:.2f}x)\n",
      24 * halo_total, gauge_bytes, d.gauge_nodes.size(), block_bytes, computed_total,
      net.bars.size(),
      static_cast<double>(computed_total) /
          static_cast<double>(std::max<std::size_t>(1, net.bars.size())));
  const std::size_t mirror = net.bars.size() - net.first_mirror_bar();
  if (mirror > 0) {
    // Each rank computes the mirror bars of its own nodes; one computes them all (their
    // partials and states), their other nodes in its halo (decomposition.hpp).
    out += fmt::format(
        "  mirror bars: {}, all computed on rank {} (their ledger partial), the others' own on "
        "each rank\n",
        mirror, d.mirror_owner);
  }
  return out;
}

}  // namespace ldem
