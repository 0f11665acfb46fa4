#pragma once
// Orientation of a particle as a unit quaternion q = (w, x, y, z), rotation matrix R(q) taking
// body-frame vectors to the world frame.
//
// Update over a time step with the world-frame angular velocity ω (constant over the step):
//   q ← exp(½ ω Δt) ⊗ q,   exp(½ ω Δt) = (cos(|ω|Δt/2), sin(|ω|Δt/2) ω/|ω|)
// the exact exponential map of a constant rotation rate (e.g. Omelyan 1998, Computers in Physics
// 12:97; Wang 2009, "A new algorithm to model the dynamics of 3-D bonded rigid bodies with
// rotations", Acta Geotechnica 4:117).  Both factors are unit quaternions, so only round-off
// moves |q| from 1; the update renormalises every step, which keeps |q| − 1 at a few ulps and
// R(q) orthonormal to round-off however many steps are taken (tests/particles/rotation_test.cpp).
// Small angles use the Taylor series of cos(x) and sin(x)/x, so ω → 0 is exact.
#include <array>
#include <cmath>

namespace ldem {

struct Quaternion {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;

  [[nodiscard]] double norm() const { return std::sqrt(w * w + x * x + y * y + z * z); }
  // Rotation matrix, row-major.
  [[nodiscard]] std::array<double, 9> matrix() const {
    return {1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z),       2.0 * (x * z + w * y),
            2.0 * (x * y + w * z),       1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y),       2.0 * (y * z + w * x),       1.0 - 2.0 * (x * x + y * y)};
  }
  [[nodiscard]] std::array<double, 3> rotate(const std::array<double, 3>& v) const {
    const auto m = matrix();
    return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
            m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
  }
};

// The steps of the update below for T = double or a lane vector (several particles at once, one
// per lane, as the particle front end's bond loop does), so that every lane does the scalar
// operations in the scalar order.  Sqrt is √ per element.
template <class T>
struct QuaternionLanes {
  T w, x, y, z;
};
// exp(φ/2) for |φ|/2 = h < 1e-4 (the caller checks): sin(h)/|φ| = ½·sinc(h) and cos(h) by their
// Taylor series to h⁴ (errors < h⁶/5040 ≈ 2e-28 and h⁶/720 ≈ 1.4e-27, far below an ulp of 1).
// A particle turns far less than 1e-4 rad per step, and the library cos was a tenth of the
// particle step's time.
template <class T>
[[gnu::always_inline]] inline QuaternionLanes<T> small_turn_quaternion(const T& phi_x,
                                                                       const T& phi_y,
                                                                       const T& phi_z, const T& h) {
  const T s = 0.5 * (1.0 - h * h / 6.0 + h * h * h * h / 120.0);
  return {1.0 - 0.5 * (h * h) + h * h * h * h / 24.0, s * phi_x, s * phi_y, s * phi_z};
}
// Hamilton product a ⊗ b (apply b, then a), then divided by its norm.
template <class T, class Sqrt>
[[gnu::always_inline]] inline QuaternionLanes<T> product_normalised(const QuaternionLanes<T>& a,
                                                                    const QuaternionLanes<T>& b,
                                                                    Sqrt sqrt) {
  const T w = a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z;
  const T x = a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y;
  const T y = a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x;
  const T z = a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w;
  const T n = sqrt(w * w + x * x + y * y + z * z);
  return {w / n, x / n, y / n, z / n};
}

// The unit quaternion of the rotation vector φ (axis φ/|φ|, angle |φ|): exp(φ/2).
inline Quaternion rotation_quaternion(const std::array<double, 3>& phi) {
  const double angle = std::sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]);
  const double h = 0.5 * angle;
  if (h < 1e-4) {
    const QuaternionLanes<double> e = small_turn_quaternion(phi[0], phi[1], phi[2], h);
    return {e.w, e.x, e.y, e.z};
  }
  const double s = std::sin(h) / angle;
  return {std::cos(h), s * phi[0], s * phi[1], s * phi[2]};
}

// q after a step Δt at world-frame angular velocity ω [rad/s] (exact for constant ω).
inline Quaternion advance_orientation(const Quaternion& q, const std::array<double, 3>& omega,
                                      double dt) {
  const Quaternion e = rotation_quaternion({omega[0] * dt, omega[1] * dt, omega[2] * dt});
  const QuaternionLanes<double> r = product_normalised<double>(
      {e.w, e.x, e.y, e.z}, {q.w, q.x, q.y, q.z}, [](double v) { return std::sqrt(v); });
  return {r.w, r.x, r.y, r.z};
}

}  // namespace ldem
