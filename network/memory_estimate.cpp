#include "memory_estimate.hpp"

#include <algorithm>
#include <cstdint>

#include "network.hpp"

namespace ldem {
namespace {

constexpr double kDouble = sizeof(double);
constexpr double kIndex = sizeof(std::uint32_t);

// solver/state.hpp: x, y, z, vx, vy, vz per node; max_strain, bar_force, bar_length, break_time
// per bar (+ min_strain when the law crushes).
constexpr double kStateBytesPerNode = 6 * kDouble;
constexpr double kStateBytesPerBar = 4 * kDouble;
// solver/simulation.hpp: inv_mass_, fx_, fy_, fz_, vnx_, vny_, vnz_.
constexpr double kIntegratorBytesPerNode = 7 * kDouble;
// solver/bar_runs.hpp: class_of (std::uint16_t per bar of the slabs); its run and slot tables
// scale with the slabs' cross-sections (0.8-1.6 B per bar on the benchmark's blocks) and are
// left out.
constexpr double kBarTableBytesPerBar = sizeof(std::uint16_t);

// Transients, per phase.
// lattice/cubic_lattice.cpp + network/network.cpp (arrange_slabs): corner_id per corner node,
// centre_id and removed_by per module; slab_of and order (std::size_t), one scratch column of
// each type (double, std::uint32_t, BarKind) per bar; lo and hi (std::size_t) per node.
constexpr double kBuildBytesPerBar = 2 * sizeof(std::size_t) + kDouble + kIndex + 1;
constexpr double kBuildBytesPerNode = 2 * sizeof(std::size_t);
constexpr double kBuildBytesPerCorner = kIndex;
constexpr double kBuildBytesPerModule = kIndex + 1;
// solver/time_step.cpp: bar_ (4 doubles: direction and EA/L0) per bar; first_slab_
// (std::uint32_t), y_ and w_ (4 doubles each), inv_sqrt_m and v (3 doubles) per node;
// solver/simulation.cpp: the owner map (3 std::int32_t per node).
constexpr double kCriticalStepBytesPerBar = 4 * kDouble;
constexpr double kCriticalStepBytesPerNode = kIndex + 8 * kDouble + kDouble + 3 * kDouble + 3 * 4;
// io/results_writer.cpp (create): xyz per node; ends (2 std::uint32_t), kind, initially_broken per
// bar.
constexpr double kResultsFileBytesPerBar = 2 * kIndex + 2;
constexpr double kResultsFileBytesPerNode = 3 * kDouble;
// Snapshot: Simulation::bar_damage per bar, the displacement/velocity buffer per node, and
// HDF5's buffer of one chunk of /snapshots/damage or max_strain (a row is one chunk,
// io/results_writer.cpp): 8 B per bar more, measured on the 1e8-bar run of bench/big_run
// (12.82 GiB during a snapshot, 10.99 GiB held).
constexpr double kSnapshotBytesPerBar = 2 * kDouble;
constexpr double kSnapshotBytesPerNode = 3 * kDouble;
// driver/fracture_observer.cpp: broken, initially_broken, break_time, damage per bar, mass per
// node; fracture/crack_analysis.cpp label_fragments: parent, size, comp_of_root per node;
// fracture/crack_tracker.cpp: broken per bar.
constexpr double kFractureBytesPerBar = 2 + kDouble + kDouble + 1;
constexpr double kFractureBytesPerNode = kDouble + 3 * kIndex;

}  // namespace

RunMemoryEstimate estimate_run_memory(const RunSizes& s) {
  RunMemoryEstimate e;
  e.bars = s.bars;
  const double crush = s.crushable ? kDouble : 0.0;
  const double network = static_cast<double>(Network::kBytesPerNode) * s.nodes +
                         static_cast<double>(Network::kBytesPerBar) * s.bars;
  const double state = kStateBytesPerNode * s.nodes + (kStateBytesPerBar + crush) * s.bars;
  e.held = {
      {"network", network},
      {"solver state", state},
      {"integrator", kIntegratorBytesPerNode * s.nodes},
      {"bar table", s.uniform_bar_parameters ? kBarTableBytesPerBar * s.bars : 0.0},
  };
  for (const MemoryTerm& t : e.held) e.held_bytes += t.bytes;

  // Each phase: what it holds + its transient.  The build holds the network only.
  const double build = kBuildBytesPerBar * s.bars + kBuildBytesPerNode * s.nodes +
                       kBuildBytesPerCorner * s.corner_nodes + kBuildBytesPerModule * s.modules +
                       kDouble * s.field_grid_points;
  // The critical step runs before the state is allocated (Simulation's constructor).
  const double critical = kCriticalStepBytesPerBar * s.bars + kCriticalStepBytesPerNode * s.nodes;
  e.transients = {
      {"build", build},
      {"critical step", critical},
      {"results file", kResultsFileBytesPerBar * s.bars + kResultsFileBytesPerNode * s.nodes},
      {"snapshot", kSnapshotBytesPerBar * s.bars + kSnapshotBytesPerNode * s.nodes},
      {"checkpoint", state},
      {"fracture", kFractureBytesPerBar * s.bars + kFractureBytesPerNode * s.nodes},
  };
  const double during_build = network;
  const double during_critical = network + e.held[3].bytes;
  for (const MemoryTerm& t : e.transients) {
    const double before = t.what == "build"           ? during_build
                          : t.what == "critical step" ? during_critical
                                                      : e.held_bytes;
    if (before + t.bytes > e.peak_bytes) {
      e.peak_bytes = before + t.bytes;
      e.peak_phase = t.what;
    }
  }
  e.peak_bytes += kProgramBytes;
  return e;
}

}  // namespace ldem
