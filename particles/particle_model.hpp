#pragma once
// A bonded packing as the one ldem Network (nodes = particle centres with their masses, bars =
// bonds of BarKind::bond carrying the *normal* part of the parallel bond: EA = E·A_b, ε_p, ε_r
// and fracture area A_b), so the existing translational solver can already run a bonded packing
// with central bonds; and the rotational data the later rotational solver needs in a side
// structure, structure of arrays, indexed like the network's nodes and bars.
//
// Bonds: every pair with gap ≤ bond_gap_tolerance·min(r_i, r_j) (neighbours.hpp); rest length =
// the centre distance (so the specimen starts unstressed); bond law from make_parallel_bond
// (constitutive/parallel_bond.hpp).  Masses ρ·(4/3)πr³ (sphere) or ρ·πr²·t (disc of thickness t);
// moments of inertia (2/5)m r² (sphere) or ½ m r² (disc about z).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "../constitutive/parallel_bond.hpp"
#include "../network/network.hpp"
#include "bonded_particle_forces.hpp"
#include "packing.hpp"

namespace ldem {

struct ParticleMaterial {
  double density = 0.0;  // ρ of the particles [kg/m³]
  BondMaterial bond;
  // Pairs closer than this times the smaller radius are bonded.  The generator leaves fitted
  // neighbours 1e-12·r apart; 1e-6 bonds exactly those (packing_test.cpp, particle_model_test).
  double bond_gap_tolerance = 1e-6;
  // Optional texture (particles/texture.hpp): the strength factor f of the bond between
  // particles i and j; 0 creates no bond (a pre-existing crack).  A bond with f < 1 has its
  // tensile strength times f and its fracture energy times f², so the whole softening diagram
  // shrinks by f in force and strain (same brittleness ε_r/ε_p); stiffness is unchanged.
  // Empty: every close pair is bonded with the material as given.
  std::function<double(std::uint32_t, std::uint32_t)> bond_strength_factor;
};

struct ParticleModel {
  Network network;
  int dimension = 3;
  double thickness = 1.0;  // t of a 2D model [m]
  // Per particle, in node order.
  std::vector<double> radius;             // [m]
  std::vector<double> moment_of_inertia;  // [kg·m²]
  // Per bond, in the network's bar order (after arrange_slabs).
  std::vector<double> bond_radius;                // R_b [m]
  std::vector<double> shear_stiffness;            // k_s [N/m]
  std::vector<double> bending_stiffness;          // k_b [N·m/rad]
  std::vector<double> twist_stiffness;            // k_t [N·m/rad]
  std::vector<double> bond_area;                  // A_b [m²]
  std::vector<double> polar_moment;               // J [m⁴]
  double cohesion = 0.0, friction_tangent = 0.0;  // Mohr–Coulomb limit of every bond
  // Per bond, only with a texture: its strength factor f (cohesion of bond b = f·cohesion).
  std::vector<double> strength_factor;
  std::size_t unbonded_particles = 0;  // particles with no bond ("rattlers")
  std::size_t bonds_not_created = 0;   // close pairs left unbonded by bond_strength_factor = 0

  // The full law of bar `b` (for the rotational solver and the tests).
  [[nodiscard]] ParallelBond bond(std::size_t b) const;
  // Unit reference direction n0 of bar b (from node_a to node_b, reference positions).
  [[nodiscard]] std::array<double, 3> reference_direction(std::size_t b) const;
};

// Throws std::invalid_argument for a bad material and for bonds that would snap back (how many,
// the longest such bond and the length limit).
ParticleModel build_particle_model(const Packing& packing, const ParticleMaterial& material);

// What the bonded-particle force model needs besides the network (bonded_particle_forces.hpp):
// radii, inertia and the bond modes of `m`, with the given contact law and walls.  Contact E and ν
// (for Hertz) default to nothing: set them on the result.
BondedParticleSpec bonded_particle_spec(const ParticleModel& m, const ContactLaw& contact,
                                        std::vector<RigidWall> walls = {});

}  // namespace ldem
