#pragma once
// Everything that evolves in time, and nothing else: what a checkpoint stores and a restart
// loads.  Bar states are stored, never recomputed.
#include <cstdint>
#include <vector>

#include "energy_ledger.hpp"

namespace ldem {

struct State {
  std::int64_t step = 0;  // steps taken
  double time = 0.0;      // t_n = step·dt [s]
  // Current positions x_n [m] (updated coordinates: large displacements come for free).
  std::vector<double> x, y, z;
  // Mid-step velocities v_{n−1/2} [m/s] of the central-difference scheme.
  std::vector<double> vx, vy, vz;
  // External force at t_n on each boundary degree of freedom [N]: first the reaction of every
  // node of every prescribed motion (motion by motion, node by node), then the applied force on
  // every node of every applied force.  Kept for the trapezoidal external-work integral.
  std::vector<double> boundary_force;
  // History variable of each bar's law: the largest tensile strain reached.
  std::vector<double> max_strain;
  // The most compressive strain reached (≤ 0), the second history variable of a law with
  // compressive failure (RochaBilinear::force with three arguments); empty when no bar crushes.
  std::vector<double> min_strain;
  // Axial force and length of each bar at the last force evaluation, for the work done on it.
  std::vector<double> bar_force, bar_length;
  // Work done on the bars of each slab so far, Σ ½(F_prev + F)·(l − l_prev) [J]: fracture
  // dissipation = this work − the energy the bars store.  Kept per slab (a fixed partition) so the
  // sum is independent of the thread count.
  std::vector<double> slab_work;
  // Time t_n of the step at which each bar broke [s]; negative if intact.
  std::vector<double> break_time;
  // Running integrals of the energy ledger.
  EnergyIntegrals integrals;

  // --- Particles only (empty for the lattice; the particle front end's force model) ---------
  // Angular velocities ω_{n−1/2} [rad/s] (world frame) and orientations q_n (unit
  // quaternion w, x, y, z relative to the reference orientation) of each particle.
  std::vector<double> wx, wy, wz;
  std::vector<double> qw, qx, qy, qz;
  // Energy the shear, bending and twist modes of each bond released so far (secant softening
  // with the normal integrity, and Mohr–Coulomb breaks) [J].
  std::vector<double> bond_dissipation;
  // Contacts of the neighbour list, by key (i·2³² + j for particles i < j, (N + w)·2³² + i for
  // particle i on wall w), with the elastic tangential displacement ξ of each [m].  A restart
  // rebuilds the list and takes the springs back by key: forces do not depend on the list.
  std::vector<std::uint64_t> contact_key;
  std::vector<double> contact_sx, contact_sy, contact_sz;
};

}  // namespace ldem
