#pragma once
// Scratch and neighbour list of the bonded-particle force model (internal to particles/: only
// bonded_particle_forces.cpp and particle_stress.cpp include it).  Nothing here is state: a
// restart rebuilds it from the State (bonded_particle_forces.hpp explains why the forces do not
// depend on it).
#include <array>
#include <cstdint>
#include <vector>

namespace ldem {

struct ParticleContact {
  std::uint64_t key = 0;
  std::uint32_t i = 0, j = 0;  // particles; for a wall contact j = wall index
  std::int64_t bond = -1;      // bar joining i and j, or −1
  bool wall = false;
};

// One touching contact's outcome, computed in parallel by contact_forces and added to the
// particles, the walls and the sums in key order afterwards.
struct ContactOutcome {
  std::array<double, 3> force{};                 // on j (pair) or on the particle (wall) [N]
  std::array<double, 3> moment_i{}, moment_j{};  // [N·m] (moment_i only for a wall contact)
  std::array<double, 3> arm_i{}, arm_j{};        // contact point from the centres (virial) [m]
  double energy = 0.0, dissipated = 0.0;         // stored (normal + tangential), friction [J]
  // Wall contacts that close or open in this step: what the wall's trapezoidal work misses of
  // the normal force's work (BondedParticleForces::contact_forces) [J].
  double wall_switch_work = 0.0;
};

struct ParticleRun {
  // The bond loop's per-particle blocks (one or two cache lines per bond end instead of one per
  // array): frame = kFrameStride per particle, row-major R(q_n) then x, y, z at t_n (gathered);
  // bond_load = kBondLoadStride per particle, the bonds' force then moment (scattered, then
  // copied to fx.. and mx..).
  static constexpr std::size_t kFrameStride = 12, kBondLoadStride = 6;
  std::vector<double> frame;
  std::vector<double> bond_load;
  // The frames hold R(q) and x of the current state: written by the node loop as it moves the
  // particles (BondedParticleForces::node_block_moved), so the bond loop starts at once; false
  // until the first such step and after a restart, when the bond loop writes them itself. bond_load
  // is zero between steps: the bond loop's gather clears each block once it has read it.
  bool frames_current = false;
  std::vector<double> n0x, n0y, n0z;  // unit reference direction of each bond
  std::vector<double> p0x, p0y, p0z;  // its twist reference normal_to(n0) (parallel_bond.hpp)
  std::vector<double> slab_shear, slab_bending, slab_twist, slab_modes;  // per slab
  std::vector<std::pair<std::uint64_t, std::uint32_t>> bond_of_pair;     // sorted by key
  std::vector<std::uint8_t> break_mode;   // per bond: BondBreak of its break in this process
  std::vector<ParticleContact> contacts;  // sorted by key, aligned with State::contact_key
  // The candidates contact_forces evaluates: the indices (in key order) of `contacts` that are
  // not joined by an intact bond.  An intact bond's pair is skipped anyway, and in a bonded
  // specimen those are nearly all the candidates (105 k of 106 k in bench/esys).  Rebuilt when
  // `bond_breaks` (counted by every code path that breaks a bond) differs from `live_breaks`,
  // and after every list build (live_breaks = kStale).
  static constexpr std::size_t kStale = static_cast<std::size_t>(-1);
  std::vector<std::uint32_t> live;
  std::size_t bond_breaks = 0, live_breaks = kStale;
  // Per live candidate (contact_forces' parallel screen): kTouching when it overlaps at t_n,
  // kOpened for a wall contact apart at t_n that touched at t_{n−1} (its outcome holds only
  // wall_switch_work), else kApart.
  static constexpr std::uint8_t kApart = 0, kTouching = 1, kOpened = 2;
  std::vector<std::uint8_t> touching;
  std::vector<ContactOutcome> outcome;  // per live candidate, where touching
  // The bond loop's work per thread, for `partition_threads` threads (BondedParticleForces::
  // partition_bond_work): slabs [slab_split[c][t], slab_split[c][t+1]) of colour c (the c-th,
  // (c+2)-th … slab counted from 0) go to thread t, contiguous and about equal in bonds, and
  // the particles owned[owned_begin[t] … owned_begin[t+1]) are the ones whose lowest slab is
  // thread t's: t reads back their loads (and writes their frames when they are not current),
  // and the node loop gives their blocks to t (BondedParticleForces::node_block_threads), so a
  // particle's blocks stay in the cache of the core that uses them (dynamic slabs and static
  // particle blocks made the frame copy 4× dearer on two threads than on one).
  int partition_threads = 0;
  std::array<std::vector<std::size_t>, 2> slab_split;
  std::vector<std::uint32_t> owned;
  std::vector<std::size_t> owned_begin;
  std::vector<double> build_x, build_y, build_z;  // positions at the last list build
  // The largest displacement of any particle from its build position seen at any step since
  // the build (BondedParticleForces::prepare), and per candidate (aligned with `contacts`)
  // its gap at the build less a margin, or −∞: a pair whose gap exceeds twice that displacement
  // has not touched since the build, so contact_forces skips it (see there).
  double moved_since_build = 0.0;
  std::vector<double> screen_gap;
  // max_i |x_i − build_i|² at the current positions: 0 at a build, then taken per block of the
  // node loop as it moves the particles (BondedParticleForces::track_displacement_block), so the
  // skin check reads no positions of its own.
  double moved2 = 0.0;
  std::vector<double> block_moved2;
  std::vector<double> build_wall_travel;  // ∫ramp of each wall at the last build
  double max_radius = 0.0, skin = 0.0;
  std::size_t builds = 0, active = 0;
  // Of the last force evaluation: contact energy, the friction work of this step's increment and
  // the correction of the walls' work over [t_{n−1}, t_n] for contacts that closed or opened in
  // it (contact_forces).
  double contact_energy = 0.0, friction_step = 0.0, wall_switch_work = 0.0;
  double shear = 0.0, bending = 0.0, twist = 0.0, modes = 0.0;
  // The sphere impactor (BondedParticleSpec::impactor): its node (n − 1, or n when there is none),
  // the contact force the particles exert on it at the last evaluation, its start position and
  // the unit direction of its launch velocity (the reading's axis).
  std::uint32_t impactor = 0;
  bool has_impactor = false;
  std::array<double, 3> impactor_force{}, impactor_start{}, impactor_axis{};
  // Virial stress (particle_stress.hpp): accumulated by the bond and contact loops when
  // `stress_on`, 6 per particle (xx, yy, zz, yz, zx, xy) [N·m] and then scaled by 1/V_i [Pa].
  bool stress_on = false;
  std::vector<double> stress;
  std::vector<double> inverse_volume;  // φ / v_i [1/m³]
  std::vector<std::uint8_t> failed;    // stress criterion: failed at the last evaluation
  std::size_t stress_broken = 0;       // bonds broken by the criterion in this process
};

}  // namespace ldem
