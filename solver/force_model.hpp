#pragma once
// What the one integrator (simulation.hpp) drives: a force model, chosen once per run.
//
// The integrator owns the state and the motion: translations (and rotations when the model has
// them), damping, prescribed motions, applied forces, external work, the energy ledger and the
// blow-up check.  A force model owns the physics between the nodes: at x_n it writes the nodal
// force −F_int (and the moments), and on a committed step the history of its laws (ε_max, the
// force and length of the last evaluation, break times), summed per slab so the ledger is the
// same bits for any thread count.  Two models exist:
//   - the lattice bars (simulation.cpp, LatticeBarForces): the bar loop, the default;
//   - bonded particles (the particle front end's BondedParticleForces): bonds as beams,
//     contacts, walls, an impactor, with rotations.
// The integrator calls the model once per step (a few virtual calls per step and per block of
// its node loop, none per bar).  The quasi-static solver (quasi_static.hpp) has its own loop and
// its own tangent assembly of the lattice bars; it uses no force model.
#include <cstddef>
#include <string>
#include <vector>

#include "energy_ledger.hpp"
#include "state.hpp"
#include "time_step.hpp"

namespace ldem {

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

// The integrator's columns a force model reads and writes, handed over once (ForceModel::bind).
// They stay valid for the Simulation's life: the integrator swaps vectors' contents, never the
// vector objects.
struct IntegratorColumns {
  State* state = nullptr;  // x_n, v_{n−1/2}, ω_{n−1/2}, q_n, the laws' history
  // Nodal force at t_n: the model writes −F_int (overwriting), the integrator then adds the
  // applied forces.  Moments the same way, for a model with rotations (else null).
  std::vector<double>* force[3] = {nullptr, nullptr, nullptr};
  std::vector<double>* moment[3] = {nullptr, nullptr, nullptr};
  // The boundary forces at t_n (the integrator's scratch, State::boundary_force at t_{n−1}):
  // the model's own degrees of freedom are [boundary_offset, boundary_offset + boundary_dofs()).
  std::vector<double>* boundary_force_now = nullptr;
  std::size_t boundary_offset = 0;
  double dt = 0.0, damping = 0.0;
  int threads = 1;
  std::size_t node_blocks = 0;  // blocks of the node loop (ForceModel::node_block_moved)
};

// The rotational degrees of freedom of a model that has them: the integrator advances ω and q
// of every node with I·ω̇ = M (scalar inertia: spheres, or discs rotating about z only).
struct RotationalInertia {
  const std::vector<double>* inertia = nullptr;  // I per node [kg·m²]
  bool planar = false;                           // discs in the xy plane: ω = (0, 0, ω_z)
};

// Per slab of bars (and the mirror group last) the sums of the last evaluation with energies,
// added in slab order: the same bits whatever the thread count.
struct SlabEnergies {
  std::vector<double> stored, dissipated, work_now;
  void resize(std::size_t groups) {
    stored.assign(groups, 0.0);
    dissipated.assign(groups, 0.0);
    work_now.assign(groups, 0.0);
  }
  // Elastic energy, work done on the bars since t_0 and the laws' own dissipation into the
  // ledger: fracture = work − stored (the laws' dissipation is reported beside it).
  void add_to(EnergyLedger& ledger) const {
    double total_stored = 0.0, bar_work = 0.0;
    for (std::size_t s = 0; s < stored.size(); ++s) {
      total_stored += stored[s];
      bar_work += work_now[s];
    }
    ledger.elastic = total_stored;
    ledger.fracture = bar_work - total_stored;
    double law_dissipation = 0.0;
    for (double d : dissipated) law_dissipation += d;
    ledger.fracture_law = law_dissipation;
  }
};

class ForceModel {
 public:
  virtual ~ForceModel() = default;
  // The critical time step of the model (a bound of ω_max, with mass-proportional damping D_f).
  [[nodiscard]] virtual CriticalStep critical_step(double damping) const = 0;
  // Non-null: the model has rotations (it writes moments; the integrator moves ω and q).
  [[nodiscard]] virtual const RotationalInertia* rotations() const { return nullptr; }
  // Boundary degrees of freedom the model loads (walls), after the motions' and the forces'.
  [[nodiscard]] virtual std::size_t boundary_dofs() const { return 0; }
  // Gauge columns of Reading::wall_force / wall_displacement.
  [[nodiscard]] virtual std::size_t gauges() const { return 0; }
  // Once, by the Simulation's constructor, after the state's common columns (and the rotations)
  // exist: checks the model against the network, sets up its own state columns and scratch.
  // Throws std::invalid_argument naming the problem.
  virtual void bind(const IntegratorColumns& columns) = 0;
  // The state was replaced (a restart): scratch derived from it is rebuilt.
  virtual void state_loaded() {}
  // Before the forces at t_n; false: a blow-up, `message` says what.
  virtual bool prepare(std::string& message) {
    (void)message;
    return true;
  }
  // Forces (and moments) at x_n; energies per slab when `energy`; on `commit` the laws' history
  // advances to t_n (measure() evaluates without committing: the state stays as it was).
  virtual void evaluate(bool energy, bool commit) = 0;
  // Adds to `work` the work of the model's own boundaries over [t_{n−1}, t_n] (into the running
  // sum, so the order of additions is the integrator's).
  virtual void add_boundary_work(double& work) const { (void)work; }
  // Energy dissipated over the last step outside the laws' history (friction) [J].
  [[nodiscard]] virtual double dissipated_in_step() const { return 0.0; }
  // The model's gauges at t_n (walls, impactor).
  virtual void read_gauges(Reading& reading) const { (void)reading; }
  // True: the node loop calls node_block_moved per block and nodes_moved after it.
  [[nodiscard]] virtual bool follows_nodes() const { return false; }
  // Nodes [lo, hi) (block blk) have moved to x_{n+1} (when `commit`), inside the parallel node
  // loop.
  virtual void node_block_moved(std::size_t blk, std::size_t lo, std::size_t hi, bool commit) {
    (void)blk, (void)lo, (void)hi, (void)commit;
  }
  virtual void nodes_moved(bool commit) { (void)commit; }
  // The thread of each block of the node loop (block_size nodes each), or empty: contiguous.
  [[nodiscard]] virtual std::vector<std::size_t> node_block_threads(std::size_t blocks,
                                                                    std::size_t block_size,
                                                                    int threads) {
    (void)blocks, (void)block_size, (void)threads;
    return {};
  }
  // The energies of the last evaluation with `energy` into the ledger: elastic, fracture and
  // fracture_law (the integrator subtracts what the bars that start broken had dissipated), and
  // the model's own terms.
  virtual void add_energies(EnergyLedger& ledger) const = 0;
};

}  // namespace ldem
