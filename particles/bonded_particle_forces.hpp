#pragma once
// The bonded-particle force model of the one integrator (solver/force_model.hpp): what a front
// end hands the Simulation besides the Network (BondedParticleSpec), and the model that turns it
// into forces and moments at every step (BondedParticleForces).
//
// Degrees of freedom: each node of the network is a particle centre with a translation (the
// network's x, v) and a rotation: angular velocity ω_{n−1/2} (world frame) and orientation q_n
// (unit quaternion, solver/rotation.hpp), which the integrator advances (solver/rotation_step.hpp).
// Particles are spheres (3D) or discs (2D, rotating about z only) with a scalar moment of
// inertia I.
//
// Per bond (bar b of the network, BarKind::bond): the law is ParallelBond
// (constitutive/parallel_bond.hpp): the normal part is the bar itself (its RochaBilinear law and
// ε_max history); shear, bending and twist are the Euler–Bernoulli beam modes, softened by the
// bar's secant integrity d(ε_max), with the optional Mohr–Coulomb shear limit.  A broken bond
// carries nothing (not even compression): the contact law takes over.
//
// Contacts: every pair of particles that overlaps and is not joined by an intact bond, and every
// particle touching a rigid wall, interacts through constitutive/contact_law.hpp (linear or
// Hertz normal, Coulomb tangential spring).  Candidate pairs come from a neighbour list with a
// skin (cell_grid.hpp), rebuilt when the largest particle displacement plus the largest
// wall displacement since the last build exceeds half the skin, so every touching pair is always
// in the list; contacts are evaluated in the order of their key (pairs (i, j), then walls), so
// forces do not depend on when the list was rebuilt.
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <memory>

#include "../constitutive/contact_law.hpp"
#include "../network/network.hpp"
#include "../solver/force_model.hpp"
#include "particle_stress.hpp"

namespace ldem {

// A rigid plane moving with a prescribed velocity: position p(t) = point + velocity·∫ramp.
// `normal` (unit) points into the specimen: a particle at signed distance s = (x − p)·n
// overlaps it by r − s.
struct RigidWall {
  std::string name;
  std::array<double, 3> point{}, normal{0.0, 1.0, 0.0}, velocity{};
  double ramp_time = 0.0;  // [s] linear ramp of the velocity from 0
};

// ∫_0^t ramp(τ) dτ [s]: the wall's displacement at t is velocity·wall_travel(wall, t).
inline double wall_travel(const RigidWall& wall, double t) {
  if (wall.ramp_time <= 0.0) return t;
  return t >= wall.ramp_time ? t - 0.5 * wall.ramp_time : 0.5 * t * t / wall.ramp_time;
}

// A sphere impactor (Oladele, Bbosa & Weatherley 2021 §2.1: the SILC steel ball is "a single, large
// DEM sphere" launched with the velocity of its drop): the network's *last* node, unbonded,
// integrated like every particle by the same central-difference scheme (its own mass and (2/5)·M·R²
// inertia), touching the particles through the contact law.  For Hertz the pair modulus is the
// two-material 1/E* = (1 − ν_p²)/E_p + (1 − ν_s²)/E_s with R* = r·R/(r + R) (Johnson, Contact
// Mechanics, eq. 4.22); the linear law uses its k_n as for any pair.  Its launch energy ½·M·|v₀|²
// is booked as external work at t_0, so the ledger closes against it (there is no other input).
struct SphereImpactor {
  std::string name = "impactor";
  double young_modulus = 0.0;        // E_s [Pa]; 0: rigid (1/E* = (1 − ν_p²)/E_p)
  double poisson_ratio = 0.3;        // ν_s
  std::array<double, 3> velocity{};  // v₀ at t_0 [m/s]
};

// The particles' physics beyond the network: per particle radius and inertia, per bond the beam
// section of its ParallelBond (the normal part is the network's bar), contacts, walls, the
// impactor and the stress criterion.
struct BondedParticleSpec {
  int dimension = 3;  // 2: discs in the xy plane, rotation about z only
  // Per particle (node order).
  std::vector<double> radius;   // [m]
  std::vector<double> inertia;  // I [kg·m²]
  // Per bond (bar order of the network; every bar is a bond).
  std::vector<double> shear_stiffness;                        // k_s [N/m]
  std::vector<double> bending_stiffness;                      // k_b [N·m/rad]
  std::vector<double> twist_stiffness;                        // k_t [N·m/rad]
  std::vector<double> bond_area;                              // A_b [m²]
  std::vector<double> polar_moment;                           // J [m⁴]
  std::vector<double> bond_radius;                            // R_b [m]
  double cohesion = std::numeric_limits<double>::infinity();  // Mohr–Coulomb c [Pa]
  double friction_tangent = 0.0;                              // tan φ of the bonds
  // Per bond (bar order), optional: its own cohesion [Pa] (a texture's weak bonds); empty:
  // every bond has `cohesion`.
  std::vector<double> bond_cohesion;

  // Contacts.  `contact` holds the tangential stiffness and μ; its normal stiffness is used as
  // is for the linear law, and for Hertz each pair's K = (4/3)·E*·√R* is computed from
  // contact_young_modulus / contact_poisson_ratio (walls rigid).
  bool contacts = true;
  ContactLaw contact;
  double contact_young_modulus = 0.0, contact_poisson_ratio = 0.25;
  double skin = 0.0;  // [m] neighbour-list skin; 0: half the smallest radius
  std::vector<RigidWall> walls;
  std::optional<SphereImpactor> impactor;  // set: the last node is the impactor

  // Virial stress per particle (particle_stress.hpp): V_i = v_i/φ with this solid fraction
  // (0: taken as 1) and, in 2D, the discs' thickness t.  The stress criterion of the GranOO
  // refractory study breaks every bond of a particle whose principal stresses leave [−σ_c, σ_t].
  double stress_solid_fraction = 0.0;
  double thickness = 1.0;  // t [m] of a 2D model
  StressCriterion failure;
};

// Upper bound of the highest angular frequency of the linearised particle system (block
// Gershgorin on M^{-1/2}·K·M^{-1/2} with the beam stiffness of every bond, each bond counted
// once more as a contact — see bonded_particle_forces.cpp for the count — and a wall contact per
// particle when there are walls).  Safe while no particle touches more particles than it has
// bonds + 1 (the test compares the bound with the measured ω_max of a cluster).
double particle_omega_bound(const std::vector<std::uint32_t>& node_a,
                            const std::vector<std::uint32_t>& node_b,
                            const std::vector<double>& bar_stiffness,
                            const std::vector<double>& rest_length, const std::vector<double>& mass,
                            const BondedParticleSpec& model);

struct ParticleRun;  // scratch and neighbour list (particle_run.hpp)

// The force model: bonds (normal bar + beam modes) in the slab colouring, then contacts and walls
// serially in key order; the virial stress and the stress criterion (particle_stress.hpp).
// Keeps `net` and `spec` by reference: both must outlive it (and the Simulation that owns it).
class BondedParticleForces final : public ForceModel {
 public:
  BondedParticleForces(const Network& net, const BondedParticleSpec& spec);
  ~BondedParticleForces() override;
  BondedParticleForces(const BondedParticleForces&) = delete;
  BondedParticleForces& operator=(const BondedParticleForces&) = delete;

  [[nodiscard]] CriticalStep critical_step(double damping) const override;
  [[nodiscard]] const RotationalInertia* rotations() const override { return &inertia_; }
  [[nodiscard]] std::size_t boundary_dofs() const override { return 3 * spec_.walls.size(); }
  [[nodiscard]] std::size_t gauges() const override {
    return spec_.walls.size() + (spec_.impactor ? 1 : 0);  // + the impactor's column
  }
  void bind(const IntegratorColumns& columns) override;
  void state_loaded() override;
  bool prepare(std::string& message) override;
  void evaluate(bool energy, bool commit) override;
  void add_boundary_work(double& work) const override;
  [[nodiscard]] double dissipated_in_step() const override;
  void read_gauges(Reading& reading) const override;
  [[nodiscard]] bool follows_nodes() const override { return true; }
  void node_block_moved(std::size_t blk, std::size_t lo, std::size_t hi, bool commit) override;
  void nodes_moved(bool commit) override;
  [[nodiscard]] std::vector<std::size_t> node_block_threads(std::size_t blocks,
                                                            std::size_t block_size,
                                                            int threads) override;
  void add_energies(EnergyLedger& ledger) const override;

  [[nodiscard]] const BondedParticleSpec& spec() const { return spec_; }
  // Contacts in the neighbour list / touching at the last force evaluation, and how often the
  // list was built.
  [[nodiscard]] std::size_t contact_candidates() const;
  [[nodiscard]] std::size_t active_contacts() const;
  [[nodiscard]] std::size_t neighbour_list_builds() const;
  // The virial stress of every particle (particle_stress.hpp), 6 per particle in the order xx,
  // yy, zz, yz, zx, xy [Pa], at the t_n of the last force evaluation that computed it: every
  // evaluation when the stress criterion is on, else after request_particle_stress(true) (e.g.
  // Simulation::measure() for an output).
  void request_particle_stress(bool on);
  [[nodiscard]] const std::vector<double>& particle_stress() const;
  // Bonds broken by the stress criterion so far.
  [[nodiscard]] std::size_t stress_broken_bonds() const;
  // How each bond broke: 0 intact (or broken before this process), else the BondBreak of the
  // law at the step it broke (bar order).  For diagnostics and tests: not part of the state.
  [[nodiscard]] const std::vector<std::uint8_t>& bond_break_modes() const;

 private:
  void setup_particles();
  void setup_impactor();
  template <bool kEnergy, bool kCommit>
  void bond_forces();
  void contact_forces(bool energy, bool commit, std::size_t wall_offset);
  void rebuild_neighbours();
  void partition_bond_work(int threads);
  // The largest squared displacement from the list build of nodes [lo, hi) (block blk), after
  // the node loop moved them; ParticleRun::moved2 is the largest of the blocks'.
  void track_displacement_block(std::size_t blk, std::size_t lo, std::size_t hi);
  // Virial stress and the stress criterion (particle_stress.cpp).
  void setup_particle_stress();
  void finish_particle_stress(bool commit);

  const Network& net_;
  const BondedParticleSpec& spec_;
  RotationalInertia inertia_;
  IntegratorColumns col_;
  State* state_ = nullptr;
  std::unique_ptr<ParticleRun> prun_;
  SlabEnergies slabs_;
};

// The particle force model of a Simulation (nullptr for another model).
class Simulation;
[[nodiscard]] const BondedParticleForces* bonded_particles(const Simulation& sim);
[[nodiscard]] BondedParticleForces* bonded_particles(Simulation& sim);

}  // namespace ldem
