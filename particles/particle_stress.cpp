// The virial stress of each particle and the stress criterion of the GranOO refractory study
// (particle_stress.hpp): member functions of BondedParticleForces, kept apart from the bond and
// contact loops that accumulate the sums (bonded_particle_forces.cpp).
#include "particle_stress.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "../constitutive/parallel_bond.hpp"
#include "bonded_particle_forces.hpp"
#include "particle_run.hpp"

namespace ldem {

void BondedParticleForces::setup_particle_stress() {
  const BondedParticleSpec& rm = spec_;
  ParticleRun& p = *prun_;
  const std::size_t n = net_.nodes.size();
  const double phi = rm.stress_solid_fraction > 0.0 ? rm.stress_solid_fraction : 1.0;
  if (!(phi <= 1.0)) {
    throw std::invalid_argument(
        "bonded-particle model: the solid fraction of the stress volume must "
        "lie in (0, 1]");
  }
  if (rm.failure.enabled &&
      !(rm.failure.tensile_strength > 0.0 && rm.failure.compressive_strength > 0.0)) {
    throw std::invalid_argument(
        "stress criterion: the tensile and compressive strengths must be > 0");
  }
  p.inverse_volume.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = rm.radius[i];
    const double v = rm.dimension == 3 ? 4.0 / 3.0 * std::numbers::pi * r * r * r
                                       : std::numbers::pi * r * r * rm.thickness;
    p.inverse_volume[i] = phi / v;
  }
  p.stress.assign(kStressComponents * n, 0.0);
  p.failed.assign(n, 0);
  p.stress_on = rm.failure.enabled;
}

// After the bond and contact loops of t_n: Σ sym(r ⊗ f) → σ_i; with the criterion, and when the
// step is committed, every intact bond of a failed particle breaks now (it carries nothing from
// t_{n+1} on).  Such a break is brittle, like a Mohr–Coulomb shear break: the shear, bending and
// twisting energy the bond stores at t_n is added to its released energy (the ledger's
// fracture_modes), less the energy the contact law takes over when the pair overlaps, and its
// normal part is marked broken, so what it stored goes to the work-based fracture term (work
// done on the bar − stored energy).  Serial, in particle and
// then bond order: the same for any thread count.
void BondedParticleForces::finish_particle_stress(bool commit) {
  ParticleRun& p = *prun_;
  if (!p.stress_on) return;
  const BondedParticleSpec& rm = spec_;
  const std::size_t n = net_.nodes.size();
  double* s = p.stress.data();
  for (std::size_t i = 0; i < n; ++i) {
    const double f = p.inverse_volume[i];
    for (int k = 0; k < kStressComponents; ++k) s[kStressComponents * i + k] *= f;
  }
  if (!rm.failure.enabled || !commit) return;
  bool any = false;
  for (std::size_t i = 0; i < n; ++i) {
    p.failed[i] = stress_criterion_fails(rm.failure, s + kStressComponents * i) ? 1 : 0;
    any = any || p.failed[i] != 0;
  }
  if (!any) return;
  const Bars& bars = net_.bars;
  double* emax = state_->max_strain.data();
  const double* er = bars.ultimate_strain.data();
  for (std::size_t b = 0; b < bars.size(); ++b) {
    const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
    if (emax[b] >= er[b] || (p.failed[a] == 0 && p.failed[c] == 0)) continue;
    // The bond's mode energies at t_n, as the bond loop computed them.
    BondPose pose;
    pose.separation = {state_->x[c] - state_->x[a], state_->y[c] - state_->y[a],
                       state_->z[c] - state_->z[a]};
    pose.reference_direction = {p.n0x[b], p.n0y[b], p.n0z[b]};
    const auto frame_a = p.frame.begin() + ParticleRun::kFrameStride * a;
    const auto frame_c = p.frame.begin() + ParticleRun::kFrameStride * c;
    std::copy(frame_a, frame_a + 9, pose.rotation_i.begin());
    std::copy(frame_c, frame_c + 9, pose.rotation_j.begin());
    const BondKinematics k = bond_kinematics(pose, bars.rest_length[b]);
    const BondDeformation& q = k.deformation;
    const double d = bars.law(b).integrity(emax[b]);
    const double ws = 0.5 * rm.shear_stiffness[b] *
                      (q.shear[0] * q.shear[0] + q.shear[1] * q.shear[1] + q.shear[2] * q.shear[2]);
    const double wb =
        0.5 * rm.bending_stiffness[b] *
        (q.bending[0] * q.bending[0] + q.bending[1] * q.bending[1] + q.bending[2] * q.bending[2]);
    const double wt = 0.5 * rm.twist_stiffness[b] * q.twist * q.twist;
    double released = d * (ws + wb + wt);
    // A bond broken in compression hands its pair to the contact law, which at once stores
    // E_c(δ) for the overlap δ = r_a + r_c − ℓ the bond had let build up: that energy comes out
    // of the bond's, not from nowhere, so it is taken off what the break dissipates.
    const double overlap = rm.radius[a] + rm.radius[c] - k.length;
    if (rm.contacts && overlap > 0.0) {
      ContactLaw law = rm.contact;
      if (law.normal_model == ContactLaw::Normal::hertz) {
        const double nu = rm.contact_poisson_ratio;
        const double r_star = rm.radius[a] * rm.radius[c] / (rm.radius[a] + rm.radius[c]);
        law.normal_stiffness =
            4.0 / 3.0 * rm.contact_young_modulus / (2.0 * (1.0 - nu * nu)) * std::sqrt(r_star);
      }
      released -= law.normal_energy(overlap);
    }
    state_->bond_dissipation[b] += released;
    emax[b] = er[b];
    state_->break_time[b] = state_->time;
    p.break_mode[b] = static_cast<std::uint8_t>(BondBreak::stress);
    ++p.stress_broken;
    ++p.bond_breaks;
  }
}

void BondedParticleForces::request_particle_stress(bool on) {
  if (!prun_) return;
  prun_->stress_on = on || spec_.failure.enabled;
}

const std::vector<double>& BondedParticleForces::particle_stress() const {
  static const std::vector<double> none;
  return prun_ ? prun_->stress : none;
}

std::size_t BondedParticleForces::stress_broken_bonds() const {
  return prun_ ? prun_->stress_broken : 0;
}

}  // namespace ldem
