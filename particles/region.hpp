#pragma once
// The region a packing fills: the intersection of the insides of a few walls (planes and
// circular cylinders).  A box (beam, prism) is six planes, a cylinder one cylindrical wall and two
// caps, a Brazilian disc (2D) one cylindrical wall along z.  Data, not a class hierarchy: the
// packing generator asks every wall for its signed distance and gradient, which is all the
// tangency fit needs (packing.cpp).
//
// Coordinates in m.  In 2D every point has z = 0 and walls are lines (planes whose normal lies in
// the xy plane) or circles (cylinders along z); "measure" is then an area [m²], else a volume [m³].
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace ldem {

using Vec3 = std::array<double, 3>;

struct Wall {
  enum class Kind : std::uint8_t { plane, cylinder };
  Kind kind = Kind::plane;
  Vec3 point{};         // plane: a point on it; cylinder: a point on its axis
  Vec3 direction{};     // plane: unit normal pointing *into* the region; cylinder: unit axis
  double radius = 0.0;  // cylinder radius [m]

  // Signed distance from c to the wall, positive on the region's side [m].
  [[nodiscard]] double distance(const Vec3& c) const {
    const Vec3 d = {c[0] - point[0], c[1] - point[1], c[2] - point[2]};
    const double along = d[0] * direction[0] + d[1] * direction[1] + d[2] * direction[2];
    if (kind == Kind::plane) return along;
    const Vec3 perp = {d[0] - along * direction[0], d[1] - along * direction[1],
                       d[2] - along * direction[2]};
    return radius - std::sqrt(perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]);
  }
  // Gradient of `distance` at c (unit length; any unit normal on the axis of a cylinder).
  [[nodiscard]] Vec3 gradient(const Vec3& c) const;
};

struct Region {
  int dimension = 3;        // 2 (discs, z = 0) or 3 (spheres)
  std::vector<Wall> walls;  // the region is where every wall's distance is ≥ 0
  Vec3 lower{}, upper{};    // bounding box (z = 0 both in 2D)
  double measure = 0.0;     // volume [m³] in 3D, area [m²] in 2D

  // Smallest wall distance: the radius of the largest ball centred at c that stays inside.
  [[nodiscard]] double distance_to_boundary(const Vec3& c) const;
};

// Axis-aligned box [lower, upper] (3D): beams, prisms, cubes.
Region box_region(const Vec3& lower, const Vec3& upper);
// Axis-aligned rectangle [lower, upper] in the xy plane (2D).
Region rectangle_region(double x_min, double y_min, double x_max, double y_max);
// Cylinder with axis along z from base_centre, radius and height (3D): UCS/triaxial specimens.
Region cylinder_region(const Vec3& base_centre, double radius, double height);
// Disc of given centre and radius in the xy plane (2D): the Brazilian test.
Region disc_region(double centre_x, double centre_y, double radius);

}  // namespace ldem
