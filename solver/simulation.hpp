#pragma once
// The one integrator: central differences with lumped masses and mass-proportional damping
// [Kosteski et al. eq. 1; docs/theory.md §3]:
//
//   M·ü + D_f·M·u̇ + F_int(x) = F_ext
//   v_{n+1/2} = [(1 − D_f·Δt/2)·v_{n−1/2} + Δt·M⁻¹·(F_ext − F_int)(x_n)] / (1 + D_f·Δt/2)
//   x_{n+1}   = x_n + Δt·v_{n+1/2}
//
// Bar lengths and directions come from the current coordinates x_n (large displacements).
// Prescribed components get the velocity their motion asks for; the reaction is the force that
// produces it: R = m·(1 + D_f·Δt/2)·(v_prescribed − v_free)/Δt.
//
// The forces come from a force model (force_model.hpp), chosen once: the lattice bars (the
// default), or the bonded particles of the particle front end, which add rotations:
// the integrator then advances ω and q the same way (rotation_step.hpp).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "../network/network.hpp"
#include "boundary.hpp"
#include "communicator.hpp"
#include "decomposition.hpp"
#include "energy_ledger.hpp"
#include "force_model.hpp"
#include "state.hpp"

namespace ldem {

struct SolverSettings {
  double damping = 0.0;    // D_f [1/s]
  double time_step = 0.0;  // Δt [s]; 0 = safety·Δt_crit
  double safety = 0.9;     // fraction of the critical step used when time_step = 0
  double end_time = 0.0;   // [s]
  // Components fixed for every node (plane strain: {false, false, true}).
  std::array<bool, 3> fixed_component{false, false, false};
  // solver.tracking_interval, read and ignored so that older case files still run: the bar loop
  // stamps every break at its step, so there is nothing to track at an interval.
  int tracking_interval = 10;
  // The lattice bar loop (simulation.cpp, LatticeBarForces): `implicit` computes the end nodes of
  // a regular lattice's bars from their runs (bar_runs.hpp) and takes their parameters from a
  // table; `reference` loads both from the network's columns; `implicit_lanes` is `implicit`
  // with the elastic bars of blocks of repetitions in vector lanes (bar_lanes.hpp; no faster on
  // the benchmark block, bench/README.md).  The same bits in all three
  // (tests/solver/bar_kernel_test.cpp).
  enum class BarKernel { reference, implicit, implicit_lanes };
  BarKernel bar_kernel = BarKernel::implicit;
};

class Simulation {
 public:
  // Node loops reduce in blocks of this many nodes (the unit a decomposed run shares out).
  static constexpr std::size_t kNodeBlock = 2048;
  // Throws std::invalid_argument (message names the problem) for a time step above the critical
  // one, or an empty node set.
  // `model`: the force model (bound to this Simulation's state here), or nullptr for the
  // lattice bars.
  Simulation(const Network& net, SolverSettings settings, std::vector<PrescribedMotion> motions,
             std::vector<AppliedForce> forces, std::vector<Probe> probes, int threads,
             std::unique_ptr<ForceModel> model = nullptr);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Advances one step, t_n → t_{n+1}.  With `record`, the ledger and the reading at t_n (the
  // start of the step) are computed on the way and kept (last_ledger, last_reading).  Returns
  // false when a non-finite value appears; `blowup_message()` then names the step and the node,
  // and the state is no longer usable.
  bool step(bool record = false);
  // The ledger and reading at the current t_n without advancing (for the end of a run).
  void measure();
  [[nodiscard]] const std::string& blowup_message() const { return blowup_; }

  // Sums over bars and nodes run in fixed blocks summed in order: bit-identical for any thread
  // count.
  [[nodiscard]] const EnergyLedger& last_ledger() const { return ledger_; }
  // Whether the last ledger shows a runaway energy (EnergyLedger::runaway with 1e-12 of the
  // energy all bars store at their peak strain, Σ ½·EA·ε_p²·L, as the floor).
  [[nodiscard]] bool energy_runaway() const { return ledger_.runaway(runaway_floor_); }
  [[nodiscard]] const Reading& last_reading() const { return reading_; }
  // Stamps bars broken but not stamped with the current time; returns how many.  The bar loop
  // stamps every committed break itself, so this finds none in a run (bench/ times it).
  std::size_t scan_broken_bars();

  [[nodiscard]] const Network& network() const { return net_; }
  // The force model (the particle front end reaches its own model's queries through it).
  [[nodiscard]] const ForceModel& force_model() const { return *model_; }
  [[nodiscard]] ForceModel& force_model() { return *model_; }
  [[nodiscard]] const State& state() const { return state_; }
  // Nodal force F_applied − F_int of the last force evaluation (axis 0, 1, 2), allocated once:
  // for the Python module's views.
  [[nodiscard]] const std::vector<double>& nodal_force(int axis) const {
    return axis == 0 ? fx_ : (axis == 1 ? fy_ : fz_);
  }
  // Nodal moments of the last force evaluation (axis 0, 1, 2) of a model with rotations (else
  // empty).
  [[nodiscard]] const std::vector<double>& nodal_moment(int axis) const {
    return axis == 0 ? mx_ : (axis == 1 ? my_ : mz_);
  }
  // For restart: replace the state (sizes are checked).
  void load_state(State s);
  [[nodiscard]] double dt() const { return dt_; }
  [[nodiscard]] double critical_time_step() const { return dt_crit_; }
  [[nodiscard]] const SolverSettings& settings() const { return settings_; }
  [[nodiscard]] const std::vector<PrescribedMotion>& motions() const { return motions_; }
  [[nodiscard]] const std::vector<Probe>& probes() const { return probes_; }
  [[nodiscard]] int threads() const { return threads_; }
  [[nodiscard]] std::size_t broken_bar_count() const;
  // Bars crushed for good in compression (ε_min ≤ ε_rc); 0 without compressive failure.
  [[nodiscard]] std::size_t crushed_bar_count() const;
  // Per-bar damage 1 − secant stiffness/EA (1 for broken bars).
  [[nodiscard]] std::vector<double> bar_damage() const;

  // Splits the run over the ranks of comm (decomposition.hpp), before the first step; one rank
  // keeps the single-process path.  Throws std::invalid_argument for what cannot be split.
  void distribute(Communicator& comm);
  [[nodiscard]] bool distributed() const { return part_ != nullptr; }
  [[nodiscard]] const Decomposition* decomposition() const { return part_.get(); }
  // The split of this model for `ranks` (ldem info --ranks).
  [[nodiscard]] Decomposition plan_decomposition(int ranks) const;
  // Collective when distributed: rank 0's node and bar state becomes the whole run's, for the
  // outputs it writes.  Nothing to do on one process.
  void gather_state();
  // Wall seconds this rank spent in the per-step exchanges (halo, gauge forces, block and slab
  // partials; waiting for slower ranks included) and in gathers for rank 0's outputs.
  [[nodiscard]] double exchange_seconds() const { return exchange_seconds_; }
  [[nodiscard]] double gather_seconds() const { return gather_seconds_; }

 private:
  bool advance(bool record, bool commit);
  const Network& net_;
  std::unique_ptr<ForceModel> model_;
  SolverSettings settings_;
  std::vector<PrescribedMotion> motions_;
  std::vector<AppliedForce> forces_;
  std::vector<Probe> probes_;
  int threads_ = 1;
  double dt_ = 0.0, dt_crit_ = 0.0;
  State state_;
  std::vector<double> inv_mass_;
  // Scratch, allocated once: nodal force, next velocity, per-block partial sums, boundary forces
  // at t_n.
  std::vector<double> fx_, fy_, fz_, vnx_, vny_, vnz_;
  std::vector<double> block_kinetic_, block_old2_, block_new2_;
  std::vector<int> block_bad_;
  // Rotations (a force model with rotations): ω_{n+1/2}, the moments at t_n, 1/I, and the
  // ledger's products per block of the node loop and summed in block order
  // (Σ I|ω−|², Σ I ω−·ω+, Σ I|ω+|²).
  const RotationalInertia* rotations_ = nullptr;
  std::vector<double> wnx_, wny_, wnz_, mx_, my_, mz_, inv_inertia_;
  std::vector<double> block_rot_old2_, block_rot_cross_, block_rot_new2_;
  double rot_old2_ = 0.0, rot_cross_ = 0.0, rot_new2_ = 0.0;
  // Which thread moves which block of nodes (node_blocks_[node_block_begin_[t] …
  // node_block_begin_[t+1]) for thread t, of threads_): contiguous halves, unless the force
  // model asks otherwise (ForceModel::node_block_threads: particles keep a particle's blocks on
  // the core that uses them in the bond loop).  No result depends on it: each block's sums are
  // its own.
  std::vector<std::size_t> node_blocks_, node_block_begin_;
  void assign_node_blocks();
  // Distributed runs (decomposition.hpp): the exchanges of one step.
  void exchange_halo();
  void share_gauge_forces();
  void share_block_sums();
  std::unique_ptr<Decomposition> part_;
  Communicator* comm_ = nullptr;
  int rank_ = 0;
  double exchange_seconds_ = 0.0, gather_seconds_ = 0.0;
  ForceModel* lattice_ = nullptr;  // the built-in bar model (simulation.cpp), when it is the model
  std::vector<int> halo_to_, halo_from_;
  std::vector<std::vector<double>> halo_send_, halo_receive_;
  std::vector<double> gauge_buffer_, block_buffer_;
  // gather_state's buffers (this rank's part; rank 0: every rank's), kept between snapshots:
  // fresh ones of a few hundred MB cost more in page faults than the transfer itself
  // (bench/README.md, snapshot_output_bench).
  std::vector<double> gather_mine_, gather_all_;
  std::vector<int> gauge_counts_, gauge_displs_, block_counts_, block_displs_;
  std::vector<double> boundary_force_now_;
  EnergyLedger ledger_;
  double initial_law_dissipation_ = 0.0;  // Σ dissipated_energy of the bars that start broken
  double runaway_floor_ = 0.0;            // see energy_runaway
  Reading reading_;
  std::string blowup_;
};

}  // namespace ldem
