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
// Bonded particles add rotations, bond modes, contacts and walls (particle_dynamics.hpp): a
// RotationalModel passed to the constructor; nullptr (the lattice) leaves every loop as it was.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "../network/network.hpp"
#include "boundary.hpp"
#include "energy_ledger.hpp"
#include "particle_dynamics.hpp"
#include "state.hpp"

namespace ldem {

struct SolverSettings {
  double damping = 0.0;    // D_f [1/s]
  double time_step = 0.0;  // Δt [s]; 0 = safety·Δt_crit
  double safety = 0.9;     // fraction of the critical step used when time_step = 0
  double end_time = 0.0;   // [s]
  // Components fixed for every node (plane strain: {false, false, true}).
  std::array<bool, 3> fixed_component{false, false, false};
  int tracking_interval = 10;  // unused since break times are stamped in the bar loop
};

// Reactions and gauge readings at one instant.
struct Reading {
  double time = 0.0;
  std::vector<double> reaction;      // per prescribed motion: Σ R over its nodes [N]
  std::vector<double> displacement;  // per prescribed motion its component's mean u, then
                                     // per probe the mean ux, uy, uz [m]
  // Particles: per wall the normal force it exerts on the specimen, F·n [N], and its
  // displacement along its normal, Δp·n [m] (both positive for a platen pushing in).
  std::vector<double> wall_force, wall_displacement;
};

struct ParticleRun;  // the particle scratch and neighbour list (particle_dynamics.cpp)

class Simulation {
 public:
  // Throws std::invalid_argument (message names the problem) for a time step above the critical
  // one, or an empty node set.
  // `rotational` (kept by pointer, must outlive the Simulation): the particle part, or nullptr.
  Simulation(const Network& net, SolverSettings settings, std::vector<PrescribedMotion> motions,
             std::vector<AppliedForce> forces, std::vector<Probe> probes, int threads,
             const RotationalModel* rotational = nullptr);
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
  [[nodiscard]] const RotationalModel* rotational() const { return rot_; }
  // Particles: contacts in the neighbour list / touching at the last force evaluation, and how
  // often the list was built.
  [[nodiscard]] std::size_t contact_candidates() const;
  [[nodiscard]] std::size_t active_contacts() const;
  [[nodiscard]] std::size_t neighbour_list_builds() const;
  // Particles: the virial stress of every particle (particle_stress.hpp), 6 per particle in the
  // order xx, yy, zz, yz, zx, xy [Pa], at the t_n of the last force evaluation that computed it:
  // every evaluation when the stress criterion is on, else after request_particle_stress(true)
  // (e.g. measure() for an output).  Empty for the lattice.
  void request_particle_stress(bool on);
  [[nodiscard]] const std::vector<double>& particle_stress() const;
  // Bonds broken by the stress criterion so far.
  [[nodiscard]] std::size_t stress_broken_bonds() const;
  [[nodiscard]] const State& state() const { return state_; }
  // Nodal force F_applied − F_int of the last force evaluation (axis 0, 1, 2), allocated once:
  // for the Python module's views.
  [[nodiscard]] const std::vector<double>& nodal_force(int axis) const {
    return axis == 0 ? fx_ : (axis == 1 ? fy_ : fz_);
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

 private:
  bool advance(bool record, bool commit);
  // F = F_applied − F_int(x_n) into f_; energies per slab when kEnergy.  Law: the kernel of the
  // network's bar law (constitutive/law_registry.hpp, visit_bar_law).
  template <bool kEnergy, bool kCommit, class Law>
  void bar_forces(const Law& law);
  // Particles (particle_dynamics.cpp): bonds (normal bar + beam modes) into f_ and the moments,
  // in the slab colouring; contacts and walls after, serially in key order.
  void setup_particles();
  void setup_impactor();
  template <bool kEnergy, bool kCommit>
  void bond_forces();
  void contact_forces(bool energy, bool commit, std::size_t wall_offset);
  void rebuild_neighbours();
  void partition_bond_work(int threads);
  // Spins and orientations of nodes [lo, hi), block blk of the node loop, and their ledger
  // products; sum_rotation_blocks adds the blocks' products in block order.
  void advance_rotation_block(std::size_t blk, std::size_t lo, std::size_t hi, bool commit);
  void sum_rotation_blocks();
  // The largest squared displacement from the list build of nodes [lo, hi) (block blk), after
  // the node loop moved them; ParticleRun::moved2 is the largest of the blocks'.
  void track_displacement_block(std::size_t blk, std::size_t lo, std::size_t hi);
  // Virial stress and the stress criterion (particle_stress.cpp).
  void setup_particle_stress();
  void finish_particle_stress(bool commit);
  const Network& net_;
  const RotationalModel* rot_ = nullptr;
  std::unique_ptr<ParticleRun> prun_;
  SolverSettings settings_;
  std::vector<PrescribedMotion> motions_;
  std::vector<AppliedForce> forces_;
  std::vector<Probe> probes_;
  int threads_ = 1;
  double dt_ = 0.0, dt_crit_ = 0.0;
  State state_;
  std::vector<double> inv_mass_;
  // Scratch, allocated once: nodal force, next velocity, per-block and per-slab partial sums,
  // boundary forces at t_n.
  std::vector<double> fx_, fy_, fz_, vnx_, vny_, vnz_;
  std::vector<double> slab_stored_, slab_dissipated_, slab_work_now_, block_kinetic_, block_old2_,
      block_new2_;
  std::vector<int> block_bad_;
  // Which thread moves which block of nodes (node_blocks_[node_block_begin_[t] …
  // node_block_begin_[t+1]) for thread t, of threads_): contiguous halves for a lattice; for
  // particles, the thread owning most of the block's particles in the bond loop
  // (ParticleRun::owned), so a particle's data stays in one core's cache from one loop to the
  // next.  No result depends on it: each block's sums are its own.
  std::vector<std::size_t> node_blocks_, node_block_begin_;
  void assign_node_blocks();
  std::vector<double> boundary_force_now_;
  EnergyLedger ledger_;
  double initial_law_dissipation_ = 0.0;  // Σ dissipated_energy of the bars that start broken
  double runaway_floor_ = 0.0;            // see energy_runaway
  Reading reading_;
  std::string blowup_;
};

}  // namespace ldem
