#include "decomposition.hpp"

#include <algorithm>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace ldem {

int Decomposition::owner_of_node(std::size_t node) const {
  const auto it = std::upper_bound(node_begin.begin(), node_begin.end(), node);
  return static_cast<int>(it - node_begin.begin()) - 1;
}

std::pair<std::size_t, std::size_t> Decomposition::group_bars(const Network& net, std::size_t g) {
  const Bars& bars = net.bars;
  if (g == bars.slab_count()) return {net.first_mirror_bar(), bars.size()};
  return {bars.slab_begin[g], bars.slab_begin[g + 1]};
}

std::size_t Decomposition::halo_nodes(int r) const {
  std::size_t count = 0;
  for (const Link& l : receive[static_cast<std::size_t>(r)]) count += l.nodes.size();
  return count;
}

Decomposition Decomposition::plan(const Network& net, std::size_t block_size, int ranks,
                                  std::vector<std::uint32_t> gauge_nodes) {
  if (ranks < 1) throw std::invalid_argument("the rank count must be at least 1");
  Decomposition d;
  const std::size_t R = static_cast<std::size_t>(ranks);
  d.ranks = ranks;
  d.block_size = block_size;
  d.nodes = net.nodes.size();
  d.blocks = (d.nodes + block_size - 1) / block_size;
  d.slabs = net.bars.slab_count();
  if (d.blocks < R) {
    throw std::invalid_argument(
        "the model has " + std::to_string(d.nodes) + " nodes, " + std::to_string(d.blocks) +
        " block(s) of " + std::to_string(block_size) + ": at most " + std::to_string(d.blocks) +
        " rank(s), not " + std::to_string(ranks));
  }
  d.block_begin.resize(R + 1);
  d.node_begin.resize(R + 1);
  for (std::size_t r = 0; r <= R; ++r) {
    d.block_begin[r] = r * d.blocks / R;
    d.node_begin[r] = std::min(d.nodes, d.block_begin[r] * block_size);
  }
  // The slabs each node's bars lie in (at most two adjacent ones: arrange_slabs checks it).
  const Bars& bars = net.bars;
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> lo(d.nodes, kNone), hi(d.nodes, 0);
  for (std::size_t s = 0; s < d.slabs; ++s) {
    for (std::size_t b = bars.slab_begin[s]; b < bars.slab_begin[s + 1]; ++b) {
      for (std::uint32_t n : {bars.node_a[b], bars.node_b[b]}) {
        lo[n] = std::min(lo[n], s);
        hi[n] = std::max(hi[n], s);
      }
    }
  }
  d.slab_lo.assign(R, 0);
  d.slab_end.assign(R, 0);
  for (std::size_t r = 0; r < R; ++r) {
    std::size_t a = kNone, e = 0;
    for (std::size_t i = d.node_begin[r]; i < d.node_begin[r + 1]; ++i) {
      if (lo[i] == kNone) continue;  // a node without bars
      a = std::min(a, lo[i]);
      e = std::max(e, hi[i] + 1);
    }
    if (a != kNone) {
      d.slab_lo[r] = a;
      d.slab_end[r] = e;
    }
  }
  // Each slab's partials and bar states from the lowest rank computing it (rank 0 for a slab
  // no rank computes: it has no bars, its partials are zero everywhere).
  d.owned_slabs.assign(R, {});
  d.owned_bars.assign(R, 0);
  d.computed_bars.assign(R, 0);
  for (std::size_t s = 0; s < d.slabs; ++s) {
    std::size_t owner = 0;
    for (std::size_t r = 0; r < R; ++r) {
      if (d.slab_lo[r] <= s && s < d.slab_end[r]) {
        owner = r;
        break;
      }
    }
    d.owned_slabs[owner].push_back(static_cast<std::uint32_t>(s));
    d.owned_bars[owner] += bars.slab_begin[s + 1] - bars.slab_begin[s];
  }
  // Mirror bars: each rank computes those of its own nodes (their forces complete, in stored
  // order after the slabs); the rank owning most of their nodes (the lowest on a tie) computes
  // every one, for the group's partials and bar states.
  const std::size_t first_mirror = net.first_mirror_bar();
  d.mirror_bars.assign(R, {});
  if (first_mirror < bars.size()) {
    std::vector<std::size_t> mirror_nodes(R, 0);
    for (std::size_t b = first_mirror; b < bars.size(); ++b) {
      ++mirror_nodes[static_cast<std::size_t>(d.owner_of_node(bars.node_a[b]))];
    }
    d.mirror_owner = static_cast<int>(std::max_element(mirror_nodes.begin(), mirror_nodes.end()) -
                                      mirror_nodes.begin());
    const std::size_t owner = static_cast<std::size_t>(d.mirror_owner);
    for (std::size_t b = first_mirror; b < bars.size(); ++b) {
      const std::size_t q = static_cast<std::size_t>(d.owner_of_node(bars.node_a[b]));
      d.mirror_bars[q].push_back(static_cast<std::uint32_t>(b));
      if (q != owner) d.mirror_bars[owner].push_back(static_cast<std::uint32_t>(b));
    }
    d.owned_slabs[static_cast<std::size_t>(d.mirror_owner)].push_back(
        static_cast<std::uint32_t>(d.slabs));
    d.owned_bars[static_cast<std::size_t>(d.mirror_owner)] += bars.size() - first_mirror;
  }
  // Halo: the nodes of a rank's slabs and mirror bars that another rank owns.
  d.receive.assign(R, {});
  d.send.assign(R, {});
  for (std::size_t r = 0; r < R; ++r) {
    std::vector<std::uint32_t> foreign;
    const auto add_foreign = [&](std::uint32_t n) {
      if (n < d.node_begin[r] || n >= d.node_begin[r + 1]) foreign.push_back(n);
    };
    for (std::uint32_t b : d.mirror_bars[r]) add_foreign(bars.node_a[b]);
    d.computed_bars[r] = d.mirror_bars[r].size();
    if (d.slab_end[r] != 0) {
      const std::size_t b0 = bars.slab_begin[d.slab_lo[r]], b1 = bars.slab_begin[d.slab_end[r]];
      d.computed_bars[r] += b1 - b0;
      for (std::size_t b = b0; b < b1; ++b) {
        add_foreign(bars.node_a[b]);
        add_foreign(bars.node_b[b]);
      }
    }
    std::sort(foreign.begin(), foreign.end());
    foreign.erase(std::unique(foreign.begin(), foreign.end()), foreign.end());
    for (std::uint32_t n : foreign) {  // ascending: grouped by owner, owners ascending
      const int q = d.owner_of_node(n);
      if (d.receive[r].empty() || d.receive[r].back().peer != q) d.receive[r].push_back({q, {}});
      d.receive[r].back().nodes.push_back(n);
    }
    for (const Link& l : d.receive[r]) {
      d.send[static_cast<std::size_t>(l.peer)].push_back({static_cast<int>(r), l.nodes});
    }
  }
  std::sort(gauge_nodes.begin(), gauge_nodes.end());
  gauge_nodes.erase(std::unique(gauge_nodes.begin(), gauge_nodes.end()), gauge_nodes.end());
  d.gauge_nodes = std::move(gauge_nodes);
  d.gauge_begin.resize(R + 1);
  for (std::size_t r = 0; r <= R; ++r) {
    d.gauge_begin[r] = static_cast<std::size_t>(
        std::lower_bound(d.gauge_nodes.begin(), d.gauge_nodes.end(), d.node_begin[r]) -
        d.gauge_nodes.begin());
  }
  return d;
}

void broadcast_state(Communicator& comm, State& state) {
  // Every member of State (state.hpp), as io/checkpoint.cpp stores them.
  std::vector<double>* doubles[] = {&state.x,
                                    &state.y,
                                    &state.z,
                                    &state.vx,
                                    &state.vy,
                                    &state.vz,
                                    &state.boundary_force,
                                    &state.max_strain,
                                    &state.min_strain,
                                    &state.bar_force,
                                    &state.bar_length,
                                    &state.slab_work,
                                    &state.break_time,
                                    &state.wx,
                                    &state.wy,
                                    &state.wz,
                                    &state.qw,
                                    &state.qx,
                                    &state.qy,
                                    &state.qz,
                                    &state.bond_dissipation,
                                    &state.contact_sx,
                                    &state.contact_sy,
                                    &state.contact_sz};
  constexpr std::size_t kVectors = std::size(doubles) + 1;  // + the contact keys
  // The sizes first, so that every rank holds the vectors at rank 0's sizes.
  std::uint64_t sizes[kVectors];
  for (std::size_t k = 0; k + 1 < kVectors; ++k) sizes[k] = doubles[k]->size();
  sizes[kVectors - 1] = state.contact_key.size();
  comm.broadcast_from_root(sizes, sizeof sizes);
  for (std::size_t k = 0; k + 1 < kVectors; ++k) {
    doubles[k]->resize(sizes[k]);
    comm.broadcast_from_root(doubles[k]->data(), sizes[k] * sizeof(double));
  }
  state.contact_key.resize(sizes[kVectors - 1]);
  comm.broadcast_from_root(state.contact_key.data(), sizes[kVectors - 1] * sizeof(std::uint64_t));
  comm.broadcast_from_root(&state.step, sizeof state.step);
  comm.broadcast_from_root(&state.time, sizeof state.time);
  static_assert(std::is_trivially_copyable_v<EnergyIntegrals>);
  comm.broadcast_from_root(&state.integrals, sizeof state.integrals);
}

}  // namespace ldem
