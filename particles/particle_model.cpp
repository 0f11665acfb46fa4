#include "particle_model.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "neighbours.hpp"

namespace ldem {

ParallelBond ParticleModel::bond(std::size_t b) const {
  ParallelBond law;
  law.normal = network.bars.law(b);
  law.rest_length = network.bars.rest_length[b];
  law.shear_stiffness = shear_stiffness[b];
  law.bending_stiffness = bending_stiffness[b];
  law.twist_stiffness = twist_stiffness[b];
  law.area = bond_area[b];
  law.polar_moment = polar_moment[b];
  law.bond_radius = bond_radius[b];
  law.cohesion = cohesion;
  law.friction_tangent = friction_tangent;
  return law;
}

std::array<double, 3> ParticleModel::reference_direction(std::size_t b) const {
  const auto& n = network.nodes;
  const std::uint32_t i = network.bars.node_a[b], j = network.bars.node_b[b];
  const double dx = n.x[j] - n.x[i], dy = n.y[j] - n.y[i], dz = n.z[j] - n.z[i];
  const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
  return {dx / l, dy / l, dz / l};
}

ParticleModel build_particle_model(const Packing& packing, const ParticleMaterial& material) {
  if (!(material.density > 0.0) || !std::isfinite(material.density)) {
    throw std::invalid_argument("particles: density must be a positive number");
  }
  if (!(material.bond_gap_tolerance >= 0.0)) {
    throw std::invalid_argument("particles: bond_gap_tolerance must be >= 0");
  }
  const int dim = packing.dimension;
  ParticleModel m;
  m.dimension = dim;
  m.thickness = material.bond.thickness;
  m.cohesion = material.bond.cohesion;
  m.friction_tangent = material.bond.friction_tangent;
  const std::size_t np = packing.size();
  m.network.nodes.reserve(np);
  m.radius = packing.radius;
  m.moment_of_inertia.resize(np);
  for (std::size_t i = 0; i < np; ++i) {
    const double r = packing.radius[i];
    const double mass = dim == 3 ? material.density * 4.0 / 3.0 * std::numbers::pi * r * r * r
                                 : material.density * std::numbers::pi * r * r * m.thickness;
    m.moment_of_inertia[i] = (dim == 3 ? 0.4 : 0.5) * mass * r * r;
    m.network.nodes.add(packing.x[i], packing.y[i], packing.z[i], mass);
  }
  const auto pairs = find_close_pairs(packing, material.bond_gap_tolerance);
  m.network.bars.reserve(pairs.size());
  std::vector<std::uint32_t> bonds_of(np, 0);
  std::size_t snap_back = 0;
  double longest_bad = 0.0, length_sum = 0.0;
  for (const ParticlePair& pr : pairs) {
    const double length = pr.gap + (packing.radius[pr.i] + packing.radius[pr.j]);
    const double ri = packing.radius[pr.i], rj = packing.radius[pr.j];
    // make_parallel_bond checks the material, then k_r; count snap-back bonds to report at once.
    BondMaterial bond_material = material.bond;
    if (material.bond_strength_factor) {
      const double f = material.bond_strength_factor(pr.i, pr.j);
      if (f <= 0.0) {
        ++m.bonds_not_created;
        continue;
      }
      if (f != 1.0) {
        bond_material.tensile_strength *= f;
        bond_material.fracture_energy *= f * f;
      }
    }
    ParallelBond law;
    try {
      law = make_parallel_bond(bond_material, ri, rj, length, dim);
    } catch (const std::invalid_argument& e) {
      if (std::string(e.what()).find("snap-back") == std::string::npos) throw;
      ++snap_back;
      longest_bad = std::max(longest_bad, length);
      continue;
    }
    m.network.bars.add(pr.i, pr.j, length, law.normal, law.area, BarKind::bond);
    ++bonds_of[pr.i];
    ++bonds_of[pr.j];
    length_sum += length;
  }
  if (snap_back > 0) {
    const BondMaterial& b = material.bond;
    std::ostringstream os;
    os << "particles: " << snap_back << " bonds would snap back (ultimate strain <= peak strain); "
       << "the longest is " << longest_bad
       << " m, bonds must be shorter than 2 G_f E / sigma_t^2 = "
       << 2.0 * b.fracture_energy * b.young_modulus / (b.tensile_strength * b.tensile_strength)
       << " m: smaller particles, a larger fracture_energy or a lower tensile_strength";
    throw std::invalid_argument(os.str());
  }
  for (std::uint32_t c : bonds_of) m.unbonded_particles += c == 0 ? 1 : 0;
  m.network.spacing = m.network.bars.size() > 0
                          ? length_sum / static_cast<double>(m.network.bars.size())
                          : 2.0 * (np > 0 ? packing.radius[0] : 0.0);
  m.network.arrange_slabs();
  // Rotational data in the arranged bar order, from each bar's own end radii.
  const std::size_t nb = m.network.bars.size();
  m.bond_radius.resize(nb);
  m.shear_stiffness.resize(nb);
  m.bending_stiffness.resize(nb);
  m.twist_stiffness.resize(nb);
  m.bond_area.resize(nb);
  m.polar_moment.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const ParallelBond law = make_parallel_bond(
        material.bond, packing.radius[m.network.bars.node_a[b]],
        packing.radius[m.network.bars.node_b[b]], m.network.bars.rest_length[b], dim);
    m.bond_radius[b] = law.bond_radius;
    m.shear_stiffness[b] = law.shear_stiffness;
    m.bending_stiffness[b] = law.bending_stiffness;
    m.twist_stiffness[b] = law.twist_stiffness;
    m.bond_area[b] = law.area;
    m.polar_moment[b] = law.polar_moment;
  }
  if (material.bond_strength_factor) {
    m.strength_factor.resize(nb);
    for (std::size_t b = 0; b < nb; ++b) {
      m.strength_factor[b] =
          material.bond_strength_factor(m.network.bars.node_a[b], m.network.bars.node_b[b]);
    }
  }
  return m;
}

BondedParticleSpec bonded_particle_spec(const ParticleModel& m, const ContactLaw& contact,
                                        std::vector<RigidWall> walls) {
  BondedParticleSpec r;
  r.dimension = m.dimension;
  r.radius = m.radius;
  r.inertia = m.moment_of_inertia;
  r.shear_stiffness = m.shear_stiffness;
  r.bending_stiffness = m.bending_stiffness;
  r.twist_stiffness = m.twist_stiffness;
  r.bond_area = m.bond_area;
  r.polar_moment = m.polar_moment;
  r.bond_radius = m.bond_radius;
  r.cohesion = m.cohesion;
  r.friction_tangent = m.friction_tangent;
  if (!m.strength_factor.empty() && std::isfinite(m.cohesion)) {
    r.bond_cohesion.resize(m.strength_factor.size());
    for (std::size_t b = 0; b < r.bond_cohesion.size(); ++b) {
      r.bond_cohesion[b] = m.cohesion * m.strength_factor[b];
    }
  }
  r.contact = contact;
  r.walls = std::move(walls);
  r.thickness = m.thickness;
  return r;
}

}  // namespace ldem
