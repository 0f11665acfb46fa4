#pragma once
// A sphere impactor appended to a bonded packing: the SILC steel ball of Oladele, Bbosa &
// Weatherley 2021 §2.1 ("a single, large DEM sphere ... prescribed with a constant velocity
// commensurate with having fallen ... from a user-specified height").  The ball becomes the
// network's last node (unbonded, mass M, inertia (2/5)·M·R²) and BondedParticleSpec::impactor is
// set; the integrator treats it as any particle (particles/bonded_particle_forces.hpp,
// SphereImpactor).
#include <array>
#include <string>

#include "bonded_particle_forces.hpp"
#include "particle_model.hpp"

namespace ldem {

struct ImpactorSpec {
  std::string name = "impactor";
  double radius = 0.0;         // R [m]
  double mass = 0.0;           // M [kg]; 0: density·(4/3)πR³
  double density = 0.0;        // [kg/m³], used when mass = 0
  double young_modulus = 0.0;  // E_s [Pa] of the Hertz pair modulus; 0: rigid
  double poisson_ratio = 0.3;
  std::array<double, 3> centre{}, velocity{};  // at t_0 [m], [m/s]
};

// Appends the impactor to `pm` (node, radius, inertia) and to `rm` (radius, inertia, impactor).
// 3D only.  Throws std::invalid_argument for a bad spec or a ball that overlaps a particle (the
// smallest gap is named).
void add_sphere_impactor(ParticleModel& pm, BondedParticleSpec& rm, const ImpactorSpec& spec);

}  // namespace ldem
