#pragma once
// Domain decomposition of an explicit lattice run over ranks, planned so that every rank's
// results are the single-process ones bit for bit (docs/parallel.md).
//
// The unit of ownership is the integrator's fixed node block (kBlock nodes, simulation.cpp):
// rank r owns the contiguous blocks [block_begin[r], block_begin[r+1]), integrates their nodes and
// forms their ledger sums.  A node's force is the sum of its bars in the slab order (even slabs,
// then odd, bars in stored order), so a rank computes every slab that touches one of its nodes:
// the contiguous hull [slab_lo[r], slab_end[r]) of those slabs, which includes ghost slabs shared
// with its neighbours (computed again there, redundantly, from the same positions: the same bar
// states).  The nodes of those slabs that the rank does not own are its halo: their positions
// come from their owners before each force evaluation.  Per-block and per-slab partial sums
// travel as values (allgather) and every rank adds them in the single-process order; no
// reduction of doubles is done by MPI.  The nodes of the boundary conditions and probes (gauge
// nodes) are known on every rank: their owners share their bar force, and each rank advances
// them itself, from the same values, in the same way.
//
// Mirror bars (a symmetry plane, network.hpp) are summed after both colours, in stored order, as
// their own group `slabs` (the ledger's last partial).  Each rank computes the mirror bars of its
// own nodes, so that their forces end in the single-process order; one rank, mirror_owner (the
// one owning most of their nodes), computes all of them, in stored order, and contributes the
// group's partials and bar states: the other mirror nodes are in its halo.
//
// Which network splits well: nodes numbered along the slab axis (the cubic lattice numbers them
// x-slowest and its slabs run along its longest axis, x on a tie).  Other numberings stay
// correct but a rank's hull grows (ldem info --ranks N shows it).
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "../network/network.hpp"
#include "communicator.hpp"
#include "state.hpp"

namespace ldem {

struct Decomposition {
  int ranks = 1;
  std::size_t block_size = 0, blocks = 0, nodes = 0, slabs = 0;
  std::vector<std::size_t> block_begin;  // ranks + 1
  std::vector<std::size_t> node_begin;   // ranks + 1: owned nodes [node_begin[r], node_begin[r+1])
  std::vector<std::size_t> slab_lo, slab_end;  // per rank: the slabs it computes
  // Per rank: the slabs whose ledger partials and bar states it contributes (each slab once);
  // the mirror group, index `slabs`, is mirror_owner's (when the network has mirror bars).
  std::vector<std::vector<std::uint32_t>> owned_slabs;
  int mirror_owner = 0;
  // Per rank: the mirror bars it computes, ascending (every one on mirror_owner).
  std::vector<std::vector<std::uint32_t>> mirror_bars;
  std::vector<std::size_t> computed_bars, owned_bars;  // per rank
  // Halo: per rank, the peers it receives positions from and, per peer, the nodes (ascending).
  struct Link {
    int peer = 0;
    std::vector<std::uint32_t> nodes;
  };
  std::vector<std::vector<Link>> receive, send;  // send[r]: what r sends, to whom
  // Gauge nodes (boundary conditions, applied forces, probes), ascending; rank r owns
  // gauge_nodes[gauge_begin[r], gauge_begin[r+1]).
  std::vector<std::uint32_t> gauge_nodes;
  std::vector<std::size_t> gauge_begin;

  [[nodiscard]] int owner_of_node(std::size_t node) const;
  [[nodiscard]] std::size_t halo_nodes(int r) const;  // received per step
  // The bars of group g: slab g, or the mirror bars for g == slabs.
  [[nodiscard]] static std::pair<std::size_t, std::size_t> group_bars(const Network& net,
                                                                      std::size_t g);
  // The network split for `ranks` (the blocks shared out by node count).  Throws
  // std::invalid_argument when it cannot be (more ranks than node blocks).
  static Decomposition plan(const Network& net, std::size_t block_size, int ranks,
                            std::vector<std::uint32_t> gauge_nodes);
};

// Collective: rank 0's state (a restart's, read from its checkpoint) becomes every rank's, bit for
// bit; every member, the vectors at rank 0's sizes.  A checkpoint is of the whole run, whatever
// the rank count that wrote it, so a run continues on any number of ranks.
void broadcast_state(Communicator& comm, State& state);

}  // namespace ldem
