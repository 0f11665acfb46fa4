#include "rotation_step.hpp"

#include <algorithm>
#include <cmath>

#include "lanes.hpp"
#include "rotation.hpp"

namespace ldem {
namespace {

// One copy of the loop per lane set (RotationStep's fields as locals of the same names).
template <class L>
[[gnu::always_inline]] inline std::array<double, 3> run(const RotationStep& step, std::size_t lo,
                                                        std::size_t hi) {
  const double *wx = step.wx, *wy = step.wy, *wz = step.wz, *mx = step.mx, *my = step.my,
               *mz = step.mz, *inv_inertia = step.inv_inertia, *inertia = step.inertia;
  double *wnx = step.wnx, *wny = step.wny, *wnz = step.wnz, *qw = step.qw, *qx = step.qx,
         *qy = step.qy, *qz = step.qz;
  const double dt = step.dt, keep = step.keep, inv_gain = step.inv_gain;
  const bool planar = step.planar, commit = step.commit;
  {
    double old2 = 0.0, cross_sum = 0.0, new2 = 0.0;
    const auto one = [&](std::size_t i) __attribute__((always_inline)) {
      const double s = dt * inv_inertia[i];
      const double nx = planar ? 0.0 : (keep * wx[i] + s * mx[i]) * inv_gain;
      const double ny = planar ? 0.0 : (keep * wy[i] + s * my[i]) * inv_gain;
      const double nz = (keep * wz[i] + s * mz[i]) * inv_gain;
      wnx[i] = nx;
      wny[i] = ny;
      wnz[i] = nz;
      if (commit) {
        const Quaternion q = advance_orientation({qw[i], qx[i], qy[i], qz[i]}, {nx, ny, nz}, dt);
        qw[i] = q.w;
        qx[i] = q.x;
        qy[i] = q.y;
        qz[i] = q.z;
      }
      const double ox = wx[i], oy = wy[i], oz = wz[i];
      old2 += inertia[i] * (ox * ox + oy * oy + oz * oz);
      cross_sum += inertia[i] * (ox * nx + oy * ny + oz * nz);
      new2 += inertia[i] * (nx * nx + ny * ny + nz * nz);
    };
    // Groups of consecutive particles, one per lane, with the scalar operations in the scalar
    // order (the small-turn quaternion and the normalised product are the same templates as
    // advance_orientation's): the same bits.  A group with a turn too large for the Taylor
    // series takes the scalar update, particle by particle.
    constexpr std::size_t kLanes = LaneTraits<L>::count;
    const auto sqrt = [](L v) __attribute__((always_inline)) {
      return LaneMath<L>::sqrt(v);
    };
    std::size_t i = lo;
    for (; i + kLanes <= hi; i += kLanes) {
      const auto col = [&](const double* c) __attribute__((always_inline)) {
        return make_lanes<L>([&](int l) { return c[i + l]; });
      };
      const L s = dt * col(inv_inertia);
      L nx{}, ny{};
      if (!planar) {
        nx = (keep * col(wx) + s * col(mx)) * inv_gain;
        ny = (keep * col(wy) + s * col(my)) * inv_gain;
      }
      const L nz = (keep * col(wz) + s * col(mz)) * inv_gain;
      for (std::size_t l = 0; l < kLanes; ++l) {
        wnx[i + l] = nx[l];
        wny[i + l] = ny[l];
        wnz[i + l] = nz[l];
      }
      if (commit) {
        const L phi_x = nx * dt, phi_y = ny * dt, phi_z = nz * dt;
        const L h = 0.5 * sqrt(phi_x * phi_x + phi_y * phi_y + phi_z * phi_z);
        bool small = true;
        for (std::size_t l = 0; l < kLanes; ++l) small &= h[l] < 1e-4;
        if (small) {
          const QuaternionLanes<L> q =
              product_normalised<L>(small_turn_quaternion<L>(phi_x, phi_y, phi_z, h),
                                    {col(qw), col(qx), col(qy), col(qz)}, sqrt);
          for (std::size_t l = 0; l < kLanes; ++l) {
            qw[i + l] = q.w[l];
            qx[i + l] = q.x[l];
            qy[i + l] = q.y[l];
            qz[i + l] = q.z[l];
          }
        } else {
          for (std::size_t l = 0; l < kLanes; ++l) {
            const Quaternion q = advance_orientation({qw[i + l], qx[i + l], qy[i + l], qz[i + l]},
                                                     {nx[l], ny[l], nz[l]}, dt);
            qw[i + l] = q.w;
            qx[i + l] = q.x;
            qy[i + l] = q.y;
            qz[i + l] = q.z;
          }
        }
      }
      const L ox = col(wx), oy = col(wy), oz = col(wz), inertia_l = col(inertia);
      const L o2 = inertia_l * (ox * ox + oy * oy + oz * oz);
      const L c2 = inertia_l * (ox * nx + oy * ny + oz * nz);
      const L n2 = inertia_l * (nx * nx + ny * ny + nz * nz);
      for (std::size_t l = 0; l < kLanes; ++l) {
        old2 += o2[l];
        cross_sum += c2[l];
        new2 += n2[l];
      }
    }
    for (; i < hi; ++i) one(i);
    return {old2, cross_sum, new2};
  }
}

std::array<double, 3> rotation_run_sse2(const RotationStep& loop, std::size_t lo, std::size_t hi) {
  return run<Lanes2>(loop, lo, hi);
}
#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx"))) std::array<double, 3> rotation_run_avx(const RotationStep& loop,
                                                                      std::size_t lo,
                                                                      std::size_t hi) {
  return run<Lanes4>(loop, lo, hi);
}
__attribute__((target("avx512f"))) std::array<double, 3> rotation_run_avx512(
    const RotationStep& loop, std::size_t lo, std::size_t hi) {
  return run<Lanes8>(loop, lo, hi);
}
#else
std::array<double, 3> rotation_run_avx(const RotationStep& loop, std::size_t lo, std::size_t hi) {
  return run<Lanes2>(loop, lo, hi);
}
std::array<double, 3> rotation_run_avx512(const RotationStep& loop, std::size_t lo,
                                          std::size_t hi) {
  return run<Lanes2>(loop, lo, hi);
}
#endif

}  // namespace

std::array<double, 3> advance_rotations(const RotationStep& step, std::size_t lo, std::size_t hi) {
  switch (lane_set()) {
    case LaneSet::avx512:
      return rotation_run_avx512(step, lo, hi);
    case LaneSet::avx:
      return rotation_run_avx(step, lo, hi);
    default:
      return rotation_run_sse2(step, lo, hi);
  }
}

}  // namespace ldem
