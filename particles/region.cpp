#include "region.hpp"

#include <algorithm>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ldem {

Vec3 Wall::gradient(const Vec3& c) const {
  if (kind == Kind::plane) return direction;
  const Vec3 d = {c[0] - point[0], c[1] - point[1], c[2] - point[2]};
  const double along = d[0] * direction[0] + d[1] * direction[1] + d[2] * direction[2];
  Vec3 perp = {d[0] - along * direction[0], d[1] - along * direction[1],
               d[2] - along * direction[2]};
  const double n = std::sqrt(perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]);
  if (n == 0.0) {
    // On the axis the distance is not differentiable; any direction normal to the axis will do.
    perp = std::abs(direction[0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
    const double a = perp[0] * direction[0] + perp[1] * direction[1] + perp[2] * direction[2];
    for (int k = 0; k < 3; ++k) perp[k] -= a * direction[k];
    const double m = std::sqrt(perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]);
    return {-perp[0] / m, -perp[1] / m, -perp[2] / m};
  }
  // distance = R − |perp|: grows towards the axis.
  return {-perp[0] / n, -perp[1] / n, -perp[2] / n};
}

double Region::distance_to_boundary(const Vec3& c) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Wall& w : walls) d = std::min(d, w.distance(c));
  return d;
}

namespace {
Wall plane(const Vec3& point, const Vec3& inward_normal) {
  Wall w;
  w.kind = Wall::Kind::plane;
  w.point = point;
  w.direction = inward_normal;
  return w;
}
void check_positive(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("region: ") + what + " must be positive and finite");
  }
}
}  // namespace

Region box_region(const Vec3& lower, const Vec3& upper) {
  Region r;
  r.dimension = 3;
  for (int d = 0; d < 3; ++d) check_positive(upper[d] - lower[d], "box extent");
  for (int d = 0; d < 3; ++d) {
    Vec3 n{};
    n[d] = 1.0;
    r.walls.push_back(plane(lower, n));
    n[d] = -1.0;
    r.walls.push_back(plane(upper, n));
  }
  r.lower = lower;
  r.upper = upper;
  r.measure = (upper[0] - lower[0]) * (upper[1] - lower[1]) * (upper[2] - lower[2]);
  return r;
}

Region rectangle_region(double x_min, double y_min, double x_max, double y_max) {
  Region r;
  r.dimension = 2;
  check_positive(x_max - x_min, "rectangle width");
  check_positive(y_max - y_min, "rectangle height");
  r.walls.push_back(plane({x_min, 0, 0}, {1, 0, 0}));
  r.walls.push_back(plane({x_max, 0, 0}, {-1, 0, 0}));
  r.walls.push_back(plane({0, y_min, 0}, {0, 1, 0}));
  r.walls.push_back(plane({0, y_max, 0}, {0, -1, 0}));
  r.lower = {x_min, y_min, 0.0};
  r.upper = {x_max, y_max, 0.0};
  r.measure = (x_max - x_min) * (y_max - y_min);
  return r;
}

Region cylinder_region(const Vec3& base_centre, double radius, double height) {
  check_positive(radius, "cylinder radius");
  check_positive(height, "cylinder height");
  Region r;
  r.dimension = 3;
  Wall side;
  side.kind = Wall::Kind::cylinder;
  side.point = base_centre;
  side.direction = {0, 0, 1};
  side.radius = radius;
  r.walls.push_back(side);
  r.walls.push_back(plane(base_centre, {0, 0, 1}));
  r.walls.push_back(plane({base_centre[0], base_centre[1], base_centre[2] + height}, {0, 0, -1}));
  r.lower = {base_centre[0] - radius, base_centre[1] - radius, base_centre[2]};
  r.upper = {base_centre[0] + radius, base_centre[1] + radius, base_centre[2] + height};
  r.measure = std::numbers::pi * radius * radius * height;
  return r;
}

Region disc_region(double centre_x, double centre_y, double radius) {
  check_positive(radius, "disc radius");
  Region r;
  r.dimension = 2;
  Wall side;
  side.kind = Wall::Kind::cylinder;
  side.point = {centre_x, centre_y, 0.0};
  side.direction = {0, 0, 1};
  side.radius = radius;
  r.walls.push_back(side);
  r.lower = {centre_x - radius, centre_y - radius, 0.0};
  r.upper = {centre_x + radius, centre_y + radius, 0.0};
  r.measure = std::numbers::pi * radius * radius;
  return r;
}

}  // namespace ldem
