// Orientation update by the exact exponential map (solver/rotation.hpp).
#include "solver/rotation.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <random>

using namespace ldem;

namespace {
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
// max |RᵀR − I| and |det R − 1|.
double orthonormality_error(const std::array<double, 9>& r) {
  double worst = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double s = 0.0;
      for (int k = 0; k < 3; ++k) s += r[3 * k + i] * r[3 * k + j];
      worst = std::max(worst, std::abs(s - (i == j ? 1.0 : 0.0)));
    }
  const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                     r[2] * (r[3] * r[7] - r[4] * r[6]);
  return std::max(worst, std::abs(det - 1.0));
}
}  // namespace

TEST_CASE("orientation stays a rotation to round-off over 1e6 random updates",
          "[particles][rotation]") {
  std::mt19937_64 rng(2024);
  Quaternion q;
  double worst_norm = 0.0, worst_matrix = 0.0;
  const double dt = 1e-6;
  for (int step = 0; step < 1000000; ++step) {
    // |ω|·Δt up to 0.17 rad per step: far beyond what a stable DEM step allows.
    const std::array<double, 3> omega = {uniform(rng, -1e5, 1e5), uniform(rng, -1e5, 1e5),
                                         uniform(rng, -1e5, 1e5)};
    q = advance_orientation(q, omega, dt);
    worst_norm = std::max(worst_norm, std::abs(q.norm() - 1.0));
    if (step % 1000 == 0) worst_matrix = std::max(worst_matrix, orthonormality_error(q.matrix()));
  }
  worst_matrix = std::max(worst_matrix, orthonormality_error(q.matrix()));
  std::printf(
      "1e6 orientation updates: worst ||q| - 1| = %.3g, worst |R^T R - I|, |det R - 1| = %.3g\n",
      worst_norm, worst_matrix);
  INFO("worst | |q| - 1 | = " << worst_norm << ", worst orthonormality error = " << worst_matrix);
  // Renormalising each step leaves |q| within a few ulps (2.2e-16) of 1, and R is quadratic in
  // q, so its error is a few ulps too, with no growth in the number of steps: 1e-14 = 45 ulps.
  CHECK(worst_norm <= 1e-14);
  CHECK(worst_matrix <= 1e-14);
}

TEST_CASE("constant spin about a fixed axis turns by exactly N*|omega|*dt",
          "[particles][rotation]") {
  const std::array<double, 3> axis = {2.0 / 7.0, 3.0 / 7.0, 6.0 / 7.0};  // unit
  const double rate = 250.0, dt = 1e-5;                                  // 2.5e-3 rad per step
  const int steps = 100000;                                              // 250 rad in total
  Quaternion q;
  for (int s = 0; s < steps; ++s) {
    q = advance_orientation(q, {rate * axis[0], rate * axis[1], rate * axis[2]}, dt);
  }
  const double angle = rate * dt * steps;
  const Quaternion exact = rotation_quaternion({angle * axis[0], angle * axis[1], angle * axis[2]});
  const auto a = q.matrix(), b = exact.matrix();
  double worst = 0.0;
  for (int k = 0; k < 9; ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
  // The exponential map is exact per step; only round-off of the product accumulates, a
  // random walk of ~√N ulps in the angle (≈ 300·2.2e-16 ≈ 7e-14); 1e-11 allows linear growth.
  CHECK(worst <= 1e-11);
  // The axis is left alone by the rotation.
  const auto v = q.rotate(axis);
  for (int k = 0; k < 3; ++k) CHECK(v[k] == Approx(axis[k]).margin(1e-12));
}

TEST_CASE("small-angle branch is continuous and spin back returns to the start",
          "[particles][rotation]") {
  // Either side of the switch at |φ|/2 = 1e-4 the two formulas agree to an ulp.
  const Quaternion below = rotation_quaternion({2e-4 * (1.0 - 1e-12), 0.0, 0.0});
  const Quaternion above = rotation_quaternion({2e-4 * (1.0 + 1e-12), 0.0, 0.0});
  CHECK(below.x == Approx(above.x).epsilon(1e-11));
  CHECK(rotation_quaternion({0.0, 0.0, 0.0}).w == 1.0);
  Quaternion q = rotation_quaternion({0.3, -0.2, 0.5});
  const Quaternion start = q;
  const std::array<double, 3> omega = {40.0, -70.0, 10.0};
  for (int s = 0; s < 1000; ++s) q = advance_orientation(q, omega, 1e-4);
  for (int s = 0; s < 1000; ++s)
    q = advance_orientation(q, {-omega[0], -omega[1], -omega[2]}, 1e-4);
  CHECK(q.w == Approx(start.w).margin(1e-12));
  CHECK(q.x == Approx(start.x).margin(1e-12));
  CHECK(q.y == Approx(start.y).margin(1e-12));
  CHECK(q.z == Approx(start.z).margin(1e-12));
}
