#include "impactor.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace ldem {

void add_sphere_impactor(ParticleModel& pm, BondedParticleSpec& rm, const ImpactorSpec& spec) {
  if (pm.dimension != 3) throw std::invalid_argument("impactor: only 3D models take an impactor");
  if (!(spec.radius > 0.0) || !std::isfinite(spec.radius)) {
    throw std::invalid_argument("impactor: the radius must be a positive number");
  }
  const double mass = spec.mass > 0.0 ? spec.mass
                                      : spec.density * 4.0 / 3.0 * std::numbers::pi * spec.radius *
                                            spec.radius * spec.radius;
  if (!(mass > 0.0) || !std::isfinite(mass)) {
    throw std::invalid_argument("impactor: give a positive mass or density");
  }
  if (!(spec.young_modulus >= 0.0) || !(spec.poisson_ratio > -1.0 && spec.poisson_ratio < 0.5)) {
    throw std::invalid_argument("impactor: E must be >= 0 and nu in (-1, 0.5)");
  }
  Network& net = pm.network;
  double min_gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < net.nodes.size(); ++i) {
    const double dx = net.nodes.x[i] - spec.centre[0], dy = net.nodes.y[i] - spec.centre[1],
                 dz = net.nodes.z[i] - spec.centre[2];
    min_gap =
        std::min(min_gap, std::sqrt(dx * dx + dy * dy + dz * dz) - pm.radius[i] - spec.radius);
  }
  if (min_gap < 0.0) {
    std::ostringstream os;
    os << "impactor: the ball overlaps the specimen by " << -min_gap
       << " m at t_0: start it above the particles";
    throw std::invalid_argument(os.str());
  }
  const double inertia = 0.4 * mass * spec.radius * spec.radius;
  net.nodes.add(spec.centre[0], spec.centre[1], spec.centre[2], mass);
  pm.radius.push_back(spec.radius);
  pm.moment_of_inertia.push_back(inertia);
  rm.radius.push_back(spec.radius);
  rm.inertia.push_back(inertia);
  SphereImpactor s;
  s.name = spec.name;
  s.young_modulus = spec.young_modulus;
  s.poisson_ratio = spec.poisson_ratio;
  s.velocity = spec.velocity;
  rm.impactor = s;
}

}  // namespace ldem
