// The bonded-particle force model (bonded_particle_forces.hpp): bond modes, contacts, walls,
// the impactor; the integrator (solver/simulation.cpp) moves the particles and their rotations.
#include "bonded_particle_forces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "../constitutive/parallel_bond.hpp"
#include "../solver/lanes.hpp"
#include "../solver/rotation.hpp"
#include "../solver/simulation.hpp"
#include "cell_grid.hpp"
#include "particle_run.hpp"

namespace ldem {
namespace {

using V3 = std::array<double, 3>;
using parallel_bond_detail::add;
using parallel_bond_detail::cross;
using parallel_bond_detail::dot;
using parallel_bond_detail::scale;
using parallel_bond_detail::sub;

// Largest |eigenvalue| of the symmetric 2×2 [[a, b], [b, c]].
double norm_sym2(double a, double b, double c) {
  return 0.5 * std::abs(a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b);
}
// Frobenius norm of a 2×2 (an upper bound of its spectral norm).
double norm_frob2(double a, double b, double c, double d) {
  return std::sqrt(a * a + b * b + c * c + d * d);
}

std::uint64_t pair_key(std::uint32_t i, std::uint32_t j) {
  return (static_cast<std::uint64_t>(i) << 32) | j;
}

// Writes particle i's frame block (ParticleRun::frame): R(q_i) row-major, then its position.
// The state's columns are taken once, by the constructor, not per particle.
struct FrameWriter {
  const double *qw, *qx, *qy, *qz, *x, *y, *z;
  double* frame;
  FrameWriter(const State& s, double* frame_blocks)
      : qw(s.qw.data()),
        qx(s.qx.data()),
        qy(s.qy.data()),
        qz(s.qz.data()),
        x(s.x.data()),
        y(s.y.data()),
        z(s.z.data()),
        frame(frame_blocks) {}
  [[gnu::always_inline]] void operator()(std::size_t i) const {
    const auto m = Quaternion{qw[i], qx[i], qy[i], qz[i]}.matrix();
    double* f = frame + ParticleRun::kFrameStride * i;
    std::copy(m.begin(), m.end(), f);
    f[9] = x[i];
    f[10] = y[i];
    f[11] = z[i];
  }
};

// The frames (R(q) row-major, then x, y, z: ParticleRun::kFrameStride = 12 doubles) of the
// particles ids[0 … lanes−1], one particle per lane: rotation[e][l] = R_l[e], position[e][l].
template <class L>
[[gnu::always_inline]] inline void gather_frames(const double* frame, const std::uint32_t* ids,
                                                 std::array<L, 9>& rotation,
                                                 std::array<L, 3>& position) {
  constexpr std::size_t kFrame = ParticleRun::kFrameStride;
  for (int e = 0; e < 9; ++e) {
    rotation[e] = make_lanes<L>([&](int l) { return frame[kFrame * ids[l] + e]; });
  }
  for (int e = 0; e < 3; ++e) {
    position[e] = make_lanes<L>([&](int l) { return frame[kFrame * ids[l] + 9 + e]; });
  }
}
// 8 lanes: each frame read as one vector of 8 and one of 4 (two loads instead of twelve), then
// transposed by shuffles (unpack, then 128- and 256-bit halves): an element-wise gather of 8
// built each lane vector from 8 masked broadcasts.  Only data moves: the same bits.
template <>
[[gnu::always_inline]] inline void gather_frames<Lanes8>(const double* frame,
                                                         const std::uint32_t* ids,
                                                         std::array<Lanes8, 9>& rotation,
                                                         std::array<Lanes8, 3>& position) {
  constexpr std::size_t kFrame = ParticleRun::kFrameStride;
  Lanes8 row[8];
  Lanes4 tail[8];
  for (int l = 0; l < 8; ++l) {
    const double* f = frame + kFrame * ids[l];
    std::memcpy(&row[l], f, sizeof(Lanes8));
    std::memcpy(&tail[l], f + 8, sizeof(Lanes4));
  }
  // 8 × 8: elements 0–7 of the frames.
  Lanes8 t[8], u[8];
  for (int r = 0; r < 8; r += 2) {
    t[r] = __builtin_shufflevector(row[r], row[r + 1], 0, 8, 2, 10, 4, 12, 6, 14);
    t[r + 1] = __builtin_shufflevector(row[r], row[r + 1], 1, 9, 3, 11, 5, 13, 7, 15);
  }
  // u[4h + 0] = elements 0 and 4 of rows 4h … 4h+3, u[4h + 1] = 1 and 5, u[4h + 2] = 2 and 6,
  // u[4h + 3] = 3 and 7.
  for (int h = 0; h < 8; h += 4) {
    u[h + 0] = __builtin_shufflevector(t[h], t[h + 2], 0, 1, 8, 9, 4, 5, 12, 13);
    u[h + 2] = __builtin_shufflevector(t[h], t[h + 2], 2, 3, 10, 11, 6, 7, 14, 15);
    u[h + 1] = __builtin_shufflevector(t[h + 1], t[h + 3], 0, 1, 8, 9, 4, 5, 12, 13);
    u[h + 3] = __builtin_shufflevector(t[h + 1], t[h + 3], 2, 3, 10, 11, 6, 7, 14, 15);
  }
  for (int e = 0; e < 4; ++e) {
    rotation[e] = __builtin_shufflevector(u[e], u[4 + e], 0, 1, 2, 3, 8, 9, 10, 11);
    rotation[4 + e] = __builtin_shufflevector(u[e], u[4 + e], 4, 5, 6, 7, 12, 13, 14, 15);
  }
  // 8 × 4: elements 8–11 (R[8], x, y, z).
  Lanes8 pair[4], q[4];
  for (int r = 0; r < 4; ++r) {
    pair[r] = __builtin_shufflevector(tail[2 * r], tail[2 * r + 1], 0, 1, 2, 3, 4, 5, 6, 7);
  }
  // q[2h] = elements 0 and 1 of rows 4h … 4h+3 (of the tails), q[2h + 1] = elements 2 and 3.
  for (int h = 0; h < 2; ++h) {
    q[2 * h] = __builtin_shufflevector(pair[2 * h], pair[2 * h + 1], 0, 4, 8, 12, 1, 5, 9, 13);
    q[2 * h + 1] =
        __builtin_shufflevector(pair[2 * h], pair[2 * h + 1], 2, 6, 10, 14, 3, 7, 11, 15);
  }
  rotation[8] = __builtin_shufflevector(q[0], q[2], 0, 1, 2, 3, 8, 9, 10, 11);
  position[0] = __builtin_shufflevector(q[0], q[2], 4, 5, 6, 7, 12, 13, 14, 15);
  position[1] = __builtin_shufflevector(q[1], q[3], 0, 1, 2, 3, 8, 9, 10, 11);
  position[2] = __builtin_shufflevector(q[1], q[3], 4, 5, 6, 7, 12, 13, 14, 15);
}

// The loads of one end of 8 bonds (force and moment, one bond per lane) added to their particles
// in lane order: shuffled into one row per bond, {F_x, F_y, F_z, M_x} and {M_y, M_z}, each added
// to the particle's block (ParticleRun::kBondLoadStride = 6) as two vectors instead of six
// scalars.  Element-wise the same additions in the same order: the same bits.
//   add_rows: block += lanes 0–3 or 4–7 (half) of f4, and pair `quarter` of m2.
[[gnu::always_inline]] inline void add_rows(double* block, const Lanes8& f4, int half,
                                            const Lanes8& m2, int quarter) {
  Lanes4 head;
  Lanes2 rest;
  std::memcpy(&head, block, sizeof head);
  std::memcpy(&rest, block + 4, sizeof rest);
  head += half == 0 ? __builtin_shufflevector(f4, f4, 0, 1, 2, 3)
                    : __builtin_shufflevector(f4, f4, 4, 5, 6, 7);
  switch (quarter) {
    case 0:
      rest += __builtin_shufflevector(m2, m2, 0, 1);
      break;
    case 1:
      rest += __builtin_shufflevector(m2, m2, 2, 3);
      break;
    case 2:
      rest += __builtin_shufflevector(m2, m2, 4, 5);
      break;
    default:
      rest += __builtin_shufflevector(m2, m2, 6, 7);
  }
  std::memcpy(block, &head, sizeof head);
  std::memcpy(block + 4, &rest, sizeof rest);
}
// rows[r] holds bonds r (elements 0–3) and r + 4 (4–7); pairs[p] holds {M_y, M_z} of the bonds
// 2q + p, q = 0 … 3 (p = 0: the even bonds, 1: the odd ones).
struct EndRows8 {
  Lanes8 rows[4], pairs[2];
};
[[gnu::always_inline]] inline EndRows8 end_rows8(const std::array<Lanes8, 3>& force,
                                                 const std::array<Lanes8, 3>& moment) {
  const Lanes8 a = __builtin_shufflevector(force[0], force[1], 0, 8, 2, 10, 4, 12, 6, 14);
  const Lanes8 b = __builtin_shufflevector(force[0], force[1], 1, 9, 3, 11, 5, 13, 7, 15);
  const Lanes8 c = __builtin_shufflevector(force[2], moment[0], 0, 8, 2, 10, 4, 12, 6, 14);
  const Lanes8 d = __builtin_shufflevector(force[2], moment[0], 1, 9, 3, 11, 5, 13, 7, 15);
  EndRows8 out;
  out.rows[0] = __builtin_shufflevector(a, c, 0, 1, 8, 9, 4, 5, 12, 13);
  out.rows[1] = __builtin_shufflevector(b, d, 0, 1, 8, 9, 4, 5, 12, 13);
  out.rows[2] = __builtin_shufflevector(a, c, 2, 3, 10, 11, 6, 7, 14, 15);
  out.rows[3] = __builtin_shufflevector(b, d, 2, 3, 10, 11, 6, 7, 14, 15);
  out.pairs[0] = __builtin_shufflevector(moment[1], moment[2], 0, 8, 2, 10, 4, 12, 6, 14);
  out.pairs[1] = __builtin_shufflevector(moment[1], moment[2], 1, 9, 3, 11, 5, 13, 7, 15);
  return out;
}
[[gnu::always_inline]] inline void add_end(double* block, const EndRows8& e, int l) {
  add_rows(block, e.rows[l & 3], l >> 2, e.pairs[l & 1], l >> 1);
}

// Sums of one slab of the bond loop.
struct SlabSums {
  double stored = 0.0, dissipated = 0.0, work = 0.0;
  double shear = 0.0, bending = 0.0, twist = 0.0, modes = 0.0;
  std::size_t breaks = 0;
};

// What the bond loop reads and writes (the columns of BondedParticleForces::bond_forces), handed to
// the per-slab kernel so that one copy of it can be compiled for AVX and one for SSE2.
struct BondLoop {
  static constexpr std::size_t kFrame = ParticleRun::kFrameStride;
  static constexpr std::size_t kLoad = ParticleRun::kBondLoadStride;
  static constexpr std::size_t kPrefetchAhead = 8;  // bonds; 8 and 16 measured alike, 4 slower
  const std::uint32_t *na, *nb;
  const double *l0, *inv_l0, *ea, *ep, *er;
  double kink_r, kink_psi;
  const double *ks, *kb, *kt, *area, *polar, *rb;
  bool shear_limit;
  double cohesion, tan_phi;
  const double* bond_cohesion;
  double* break_time;
  std::uint8_t* break_mode;
  double now;
  double *emax, *f_prev, *l_prev, *bond_diss;
  double *frame, *bond_load;
  const double *n0x, *n0y, *n0z, *p0x, *p0y, *p0z;
  const std::size_t* begin;
  bool stress_on;
  double* stress;

  // The bonds of slab s, in stored order (see bond_forces).
  template <bool kEnergy, bool kCommit, class L>
  [[gnu::always_inline]] SlabSums run_slab(std::size_t s) const {
    SlabSums sums;
    double& stored = sums.stored;
    double& dissipated = sums.dissipated;
    double& work = sums.work;
    double& e_shear = sums.shear;
    double& e_bending = sums.bending;
    double& e_twist = sums.twist;
    double& modes = sums.modes;
    std::size_t& breaks = sums.breaks;
    // The law of bond b at its current length and deformation: advances and (on commit)
    // stores its state, books its sums, and returns its generalised forces in r; false when
    // it carries nothing (broken).  Called per bond in stored order, by the lane groups and
    // by the scalar tail alike.
    const auto respond = [&](std::size_t b, double length, const BondDeformation& q,
                             BondResponse& r) __attribute__((always_inline)) {
      const double strain = length * inv_l0[b] - 1.0;
      // Bond b's law (constitutive/parallel_bond.hpp) from its columns: the normal part is the
      // network's bar; the Mohr–Coulomb limit is on for every bond or for none.
      const ParallelBond law{RochaBilinear{ea[b], ep[b], er[b], kink_r, kink_psi},
                             l0[b],
                             ks[b],
                             kb[b],
                             kt[b],
                             area[b],
                             polar[b],
                             rb[b],
                             shear_limit ? (bond_cohesion ? bond_cohesion[b] : cohesion)
                                         : std::numeric_limits<double>::infinity(),
                             tan_phi};
      const double history_before = emax[b];
      r = law.respond(strain, q, BondState{history_before, bond_diss[b], false});
      // The network keeps one history column per bar, ε_max: a bond broken in shear is marked
      // broken there (ε_max = ε_r), so every reader of ε_max ≥ ε_r (the contacts, the broken
      // counts, the fracture tracking, a restart) sees it broken; what its normal part stored
      // then goes to the work-based fracture term (work done on the bar − stored energy), and
      // the beam modes' release to bond_dissipation.
      const double history = r.mode == BondBreak::shear ? er[b] : r.state.max_normal_strain;
      double diss = bond_diss[b];
      // (Not at a tension break: the loop has never booked the beam modes' last secant release
      // d_before·W there, which the law books; docs/architecture.md, Known debts.)
      if (r.mode != BondBreak::tension) diss += r.softening_release;
      if (r.mode == BondBreak::shear) diss += r.beam_break_release;
      const double force = r.normal_force;  // 0 once broken
      work += 0.5 * (f_prev[b] + force) * (length - l_prev[b]);
      if constexpr (kCommit) {
        if (history >= er[b] && history_before < er[b]) {
          break_time[b] = now;
          break_mode[b] = static_cast<std::uint8_t>(r.mode);
          ++breaks;
        }
        emax[b] = history;
        f_prev[b] = force;
        l_prev[b] = length;
        bond_diss[b] = diss;
      }
      if constexpr (kEnergy) {
        if (history < er[b]) stored += r.energy_normal;
        dissipated += law.normal.dissipated_energy(history, l0[b]);
        e_shear += r.energy_shear;
        e_bending += r.energy_bending;
        e_twist += r.energy_twist;
        modes += diss;
      }
      return history < er[b];
    };
    // Bond b's loads added to its two particles (and the virial), in stored order.
    const auto scatter = [&](std::size_t b, const BondLoads& loads, const V3& separation)
        __attribute__((always_inline)) {
      const std::uint32_t a = na[b], c = nb[b];
      double* load_a = bond_load + kLoad * a;
      double* load_c = bond_load + kLoad * c;
      for (int e = 0; e < 3; ++e) {
        load_a[e] += loads.force_i[e];
        load_c[e] += loads.force_j[e];
        load_a[3 + e] += loads.moment_i[e];
        load_c[3 + e] += loads.moment_j[e];
      }
      if (stress_on) {
        // The bond acts at the midpoint of the centres: r = ±(x_c − x_a)/2.
        const V3 half = scale(0.5, separation);
        add_virial(stress + kStressComponents * a, half, loads.force_i);
        add_virial(stress + kStressComponents * c, scale(-1.0, half), loads.force_j);
      }
    };
    // Lane l of a lane group's loads scattered as bond b0 + l.
    const auto scatter_lane = [&](std::size_t b0, std::size_t l, const BondLoadsT<L>& lv,
                                  const std::array<L, 3>& separation)
        __attribute__((always_inline)) {
      BondLoads loads;
      for (int e = 0; e < 3; ++e) {
        loads.force_i[e] = lv.force_i[e][l];
        loads.force_j[e] = lv.force_j[e][l];
        loads.moment_i[e] = lv.moment_i[e][l];
        loads.moment_j[e] = lv.moment_j[e][l];
      }
      scatter(b0 + l, loads, {separation[0][l], separation[1][l], separation[2][l]});
    };
    const std::size_t first = begin[s], end = begin[s + 1];
    // The partner c is scattered in memory (within a Morton neighbourhood): fetch its
    // blocks a few bonds ahead, so their cache misses overlap the arithmetic of this bond.
    const auto prefetch = [&](std::size_t b) __attribute__((always_inline)) {
      if (b < end) {
        const std::uint32_t c_ahead = nb[b];
        __builtin_prefetch(frame + kFrame * c_ahead);
        __builtin_prefetch(frame + kFrame * c_ahead + 8);
        __builtin_prefetch(bond_load + kLoad * c_ahead, 1);
      }
    };
    // Groups of kLanes consecutive bonds: the kinematics and the back-mapping to loads
    // (most of the arithmetic) one bond per lane, the law and the scatter per bond in stored
    // order.  The laws of a group do not read what its scatters write, so each bond sees
    // and produces exactly what the one-bond-at-a-time loop did: the same bits.
    constexpr std::size_t kLanes = LaneTraits<L>::count;
    std::size_t b = first;
    for (; b + kLanes <= end; b += kLanes) {
      for (std::size_t l = 0; l < kLanes; ++l) prefetch(b + l + kPrefetchAhead);
      std::array<L, 9> rot_a, rot_c;
      std::array<L, 3> pos_a, pos_c, separation;
      gather_frames<L>(frame, na + b, rot_a, pos_a);
      gather_frames<L>(frame, nb + b, rot_c, pos_c);
      for (int e = 0; e < 3; ++e) separation[e] = pos_c[e] - pos_a[e];
      const auto bond_lanes = [&](const double* column) {
        return make_lanes<L>([&](int l) { return column[b + l]; });
      };
      const std::array<L, 3> n0 = {bond_lanes(n0x), bond_lanes(n0y), bond_lanes(n0z)};
      const std::array<L, 3> p0 = {bond_lanes(p0x), bond_lanes(p0y), bond_lanes(p0z)};
      const L rest = bond_lanes(l0);
      const BondKinematicsT<L> k =
          bond_kinematics_lanes<L>(separation, n0, p0, rot_a.data(), rot_c.data(), rest);
      if constexpr (!kEnergy) {
        // The common case, every lane of the group undamaged after this step (ε_max ≤ ε_p) and
        // no Mohr–Coulomb limit to test: the law's operations (ParallelBond::respond) lane-wise,
        // the beam modes through its own beam_action at d = 1.  There the normal part is linear
        // (F = EA·ε), the integrity is exactly 1 (so d·k·q = k·q and the modes release
        // (1 − 1)·W = 0, leaving bond_diss as it is), nothing breaks, and every bond carries:
        // each lane gets the bits respond gives it, and the work is summed in stored order.
        const L strain = k.length * bond_lanes(inv_l0) - 1.0;
        const L before = bond_lanes(emax);
        const L history = before < strain ? strain : before;  // std::max(ε_max, ε) per lane
        const auto undamaged = (history <= bond_lanes(ep)) & (history < bond_lanes(er));
        bool all_undamaged = !shear_limit;
        for (std::size_t l = 0; l < kLanes; ++l) all_undamaged &= undamaged[l] != 0;
        if (all_undamaged) {
          BondActionT<L> action;
          action.normal_force = bond_lanes(ea) * strain;
          const BeamActionT<L> beam = beam_action<L>(L{} + 1.0, bond_lanes(ks), bond_lanes(kb),
                                                     bond_lanes(kt), k.deformation);
          action.shear_force = beam.shear_force;
          action.bending_moment = beam.bending_moment;
          action.twist_moment = beam.twist_moment;
          const L step_work =
              0.5 * (bond_lanes(f_prev) + action.normal_force) * (k.length - bond_lanes(l_prev));
          for (std::size_t l = 0; l < kLanes; ++l) work += step_work[l];
          if constexpr (kCommit) {
            for (std::size_t l = 0; l < kLanes; ++l) {
              emax[b + l] = history[l];
              f_prev[b + l] = action.normal_force[l];
              l_prev[b + l] = k.length[l];
            }
          }
          const BondLoadsT<L> lv = bond_loads_lanes<L>(k, action, rest);
          if constexpr (kLanes == 8) {
            if (!stress_on) {  // (the virial takes the per-bond path below)
              const EndRows8 end_i = end_rows8(lv.force_i, lv.moment_i);
              const EndRows8 end_j = end_rows8(lv.force_j, lv.moment_j);
              for (int l = 0; l < 8; ++l) {
                add_end(bond_load + kLoad * na[b + l], end_i, l);
                add_end(bond_load + kLoad * nb[b + l], end_j, l);
              }
              continue;
            }
          }
          for (std::size_t l = 0; l < kLanes; ++l) {
            scatter_lane(b, l, lv, separation);
          }
          continue;
        }
      }
      BondResponse r[kLanes];
      bool carries[kLanes];
      for (std::size_t l = 0; l < kLanes; ++l) {
        const BondDeformationT<L>& qv = k.deformation;
        BondDeformation q;
        q.normal_elongation = qv.normal_elongation[l];
        q.shear = {qv.shear[0][l], qv.shear[1][l], qv.shear[2][l]};
        q.bending = {qv.bending[0][l], qv.bending[1][l], qv.bending[2][l]};
        q.twist = qv.twist[l];
        carries[l] = respond(b + l, k.length[l], q, r[l]);
      }
      BondActionT<L> action;
      action.normal_force = make_lanes<L>([&](int l) { return r[l].normal_force; });
      for (int e = 0; e < 3; ++e) {
        action.shear_force[e] = make_lanes<L>([&](int l) { return r[l].shear_force[e]; });
        action.bending_moment[e] = make_lanes<L>([&](int l) { return r[l].bending_moment[e]; });
      }
      action.twist_moment = make_lanes<L>([&](int l) { return r[l].twist_moment; });
      const BondLoadsT<L> lv = bond_loads_lanes<L>(k, action, rest);
      for (std::size_t l = 0; l < kLanes; ++l) {
        if (carries[l]) scatter_lane(b, l, lv, separation);
      }
    }
    // The slab's last bonds, one at a time (the same operations as one lane).
    for (; b < end; ++b) {
      prefetch(b + kPrefetchAhead);
      const double* frame_a = frame + kFrame * na[b];
      const double* frame_c = frame + kFrame * nb[b];
      const V3 separation = {frame_c[9] - frame_a[9], frame_c[10] - frame_a[10],
                             frame_c[11] - frame_a[11]};
      const BondKinematics k = bond_kinematics(separation, {n0x[b], n0y[b], n0z[b]},
                                               {p0x[b], p0y[b], p0z[b]}, frame_a, frame_c, l0[b]);
      BondResponse r;
      if (!respond(b, k.length, k.deformation, r)) continue;
      scatter(b, bond_loads(k, r, l0[b]), separation);
    }
    return sums;
  }
};

// One slab with 2 lanes (SSE2, every x86-64), 4 (AVX) or 8 (AVX-512F): each wider function alone
// is compiled for its instruction set, and called only when the CPU has it.  The same bits
// whichever runs (LaneMath above).
template <bool kEnergy, bool kCommit>
SlabSums bond_slab_sse2(const BondLoop& loop, std::size_t s) {
  return loop.run_slab<kEnergy, kCommit, Lanes2>(s);
}
#if defined(__x86_64__) || defined(__i386__)
template <bool kEnergy, bool kCommit>
__attribute__((target("avx"))) SlabSums bond_slab_avx(const BondLoop& loop, std::size_t s) {
  return loop.run_slab<kEnergy, kCommit, Lanes4>(s);
}
template <bool kEnergy, bool kCommit>
__attribute__((target("avx512f"))) SlabSums bond_slab_avx512(const BondLoop& loop, std::size_t s) {
  return loop.run_slab<kEnergy, kCommit, Lanes8>(s);
}
#else
template <bool kEnergy, bool kCommit>
SlabSums bond_slab_avx(const BondLoop& loop, std::size_t s) {
  return loop.run_slab<kEnergy, kCommit, Lanes2>(s);
}
template <bool kEnergy, bool kCommit>
SlabSums bond_slab_avx512(const BondLoop& loop, std::size_t s) {
  return loop.run_slab<kEnergy, kCommit, Lanes2>(s);
}
#endif

template <bool kEnergy, bool kCommit>
SlabSums bond_slab(const BondLoop& loop, std::size_t s) {
  switch (lane_set()) {
    case LaneSet::avx512:
      return bond_slab_avx512<kEnergy, kCommit>(loop, s);
    case LaneSet::avx:
      return bond_slab_avx<kEnergy, kCommit>(loop, s);
    case LaneSet::sse2:
      break;
  }
  return bond_slab_sse2<kEnergy, kCommit>(loop, s);
}

}  // namespace

double particle_omega_bound(const std::vector<std::uint32_t>& node_a,
                            const std::vector<std::uint32_t>& node_b,
                            const std::vector<double>& bar_stiffness,
                            const std::vector<double>& rest_length, const std::vector<double>& mass,
                            const BondedParticleSpec& model) {
  // Block Gershgorin: λ_max(D K D) ≤ max_i Σ_j ‖(D K D)_ij‖₂ with D = diag(1/√m, 1/√I) per
  // particle.  A beam of length L in its own frame is block diagonal: axial (k_n), twist (k_t)
  // and two transverse (displacement, rotation) pairs with the Euler–Bernoulli matrices
  //   K_ii = [[k_s, k_s L/2], [k_s L/2, k_s L²/3]],  K_ij = [[−k_s, k_s L/2], [−k_s L/2, k_s L²/6]]
  // (k_s = 12EI/L³).  A contact is bounded the same way with k_n, k_t and lever arm r.
  const std::size_t n = mass.size();
  std::vector<double> row(n, 0.0);
  // ‖D_i K_ii D_i‖ (+ ‖D_i K_ij D_j‖ unless the other end is rigid, mj = 0) of one beam.
  const auto beam = [](double mi, double ii, double mj, double ij, double kn, double ks, double kt,
                       double l) {
    double self = std::max(kn / mi, kt / ii);
    self = std::max(self,
                    norm_sym2(ks / mi, 0.5 * ks * l / std::sqrt(mi * ii), ks * l * l / (3.0 * ii)));
    if (mj == 0.0) return self;
    const double smm = 1.0 / std::sqrt(mi * mj), sii = 1.0 / std::sqrt(ii * ij);
    double off = std::max(kn * smm, kt * sii);
    off = std::max(off, norm_frob2(ks * smm, 0.5 * ks * l / std::sqrt(mi * ij),
                                   0.5 * ks * l / std::sqrt(ii * mj), ks * l * l / 6.0 * sii));
    return self + off;
  };
  // Contact stiffness: the linear k_n, or the Hertz tangent 1.5·K·√δ at an overlap of 5% of the
  // smaller radius (far beyond what the contacts of a loaded specimen reach).
  const auto contact_kn = [&](double ri, double rj) {
    const ContactLaw& c = model.contact;
    if (c.normal_model == ContactLaw::Normal::linear) return c.normal_stiffness;
    const double nu = model.contact_poisson_ratio;
    const double e_star = rj > 0.0 ? model.contact_young_modulus / (2.0 * (1.0 - nu * nu))
                                   : model.contact_young_modulus / (1.0 - nu * nu);
    const double r_star = rj > 0.0 ? ri * rj / (ri + rj) : ri;
    const double k = 4.0 / 3.0 * e_star * std::sqrt(r_star);
    return 1.5 * k * std::sqrt(0.05 * std::min(ri, rj > 0.0 ? rj : ri));
  };
  std::vector<double> bonds(n, 0.0);
  for (std::size_t b = 0; b < node_a.size(); ++b) {
    const std::uint32_t i = node_a[b], j = node_b[b];
    const double l = rest_length[b], kn = bar_stiffness[b] / l;
    const double ks = model.shear_stiffness[b], kt = model.twist_stiffness[b];
    row[i] += beam(mass[i], model.inertia[i], mass[j], model.inertia[j], kn, ks, kt, l);
    row[j] += beam(mass[j], model.inertia[j], mass[i], model.inertia[i], kn, ks, kt, l);
    bonds[i] += 1.0;
    bonds[j] += 1.0;
  }
  if (model.contacts) {
    // Each particle touching as many others as it has bonds, plus one (a broken bond's pair, a
    // fragment or rattler arriving), each as light and small as the lightest particle, plus a
    // wall.  The tangential spring with lever arm r, K_ii = kt·[[1, r], [r, r²]], is written as
    // a beam with k_s = kt, L = 2r (k_s L/2 = kt·r; k_s L²/3 = (4/3) kt r², on the safe side).
    std::uint32_t lightest = 0;
    for (std::uint32_t i = 0; i < n; ++i) lightest = mass[i] < mass[lightest] ? i : lightest;
    const double ml = mass[lightest], il = model.inertia[lightest], rl = model.radius[lightest];
    const double kt = model.contact.tangential_stiffness;
    for (std::uint32_t i = 0; i < n; ++i) {
      const double ri = model.radius[i];
      row[i] += (bonds[i] + 1.0) *
                beam(mass[i], model.inertia[i], ml, il, contact_kn(ri, rl), kt, 0.0, 2.0 * ri);
      if (!model.walls.empty()) {
        row[i] += beam(mass[i], model.inertia[i], 0.0, 0.0, contact_kn(ri, 0.0), kt, 0.0, 2.0 * ri);
      }
    }
  }
  if (model.contacts && model.impactor && n > 1) {
    // The impactor (last node, mass M ≫ m) may touch every particle at once.  Weighted
    // Gershgorin (the eigenvalues of S⁻¹·A·S are those of A): scaling the impactor's row by
    // σ = √N_p keeps both its row, Σ_i (self + off_i/σ), and each particle's extra σ·off_i small
    // (off_i ~ k/√(m·M)), instead of N_p·k/√(m·M) in the impactor's row.  Contact stiffness of
    // a pair as for a wall (R* ≤ r, E* ≤ E_p/(1 − ν_p²)), the two-material E* when E_s > 0.
    const std::size_t s = n - 1;
    const double ms = mass[s], is = model.inertia[s], rs = model.radius[s];
    const double sigma = std::sqrt(static_cast<double>(s));
    const double kt = model.contact.tangential_stiffness;
    const double nu = model.contact_poisson_ratio;
    double inv_e = (1.0 - nu * nu) / model.contact_young_modulus;
    if (model.impactor->young_modulus > 0.0) {
      const double nus = model.impactor->poisson_ratio;
      inv_e += (1.0 - nus * nus) / model.impactor->young_modulus;
    }
    for (std::uint32_t i = 0; i < s; ++i) {
      const double ri = model.radius[i], mi = mass[i], ii = model.inertia[i];
      double kn = model.contact.normal_stiffness;
      if (model.contact.normal_model == ContactLaw::Normal::hertz) {
        kn = 1.5 * 4.0 / 3.0 / inv_e * std::sqrt(ri) * std::sqrt(0.05 * ri);
      }
      // ‖D_i K_is D_s‖ ≤ the sum of its blocks' norms (translation–translation, the two
      // translation–rotation couplings with arms R and r, rotation–rotation).
      const double off = std::max(kn, kt) / std::sqrt(mi * ms) + kt * rs / std::sqrt(mi * is) +
                         kt * ri / std::sqrt(ii * ms) + kt * ri * rs / std::sqrt(ii * is);
      row[i] += beam(mi, ii, 0.0, 0.0, kn, kt, 0.0, 2.0 * ri) + sigma * off;
      row[s] += beam(ms, is, 0.0, 0.0, kn, kt, 0.0, 2.0 * rs) + off / sigma;
    }
  }
  double lambda = 0.0;
  for (double r : row) lambda = std::max(lambda, r);
  return std::sqrt(lambda);
}

void BondedParticleForces::setup_particles() {
  const BondedParticleSpec& rm = spec_;
  const std::size_t n = net_.nodes.size(), nb = net_.bars.size();
  const auto check = [&](const std::vector<double>& v, std::size_t size, const char* what) {
    if (v.size() != size) {
      throw std::invalid_argument(std::string("bonded-particle model: ") + what + " has " +
                                  std::to_string(v.size()) + " values for " + std::to_string(size));
    }
  };
  check(rm.radius, n, "radius");
  check(rm.inertia, n, "inertia");
  check(rm.shear_stiffness, nb, "shear_stiffness");
  check(rm.bending_stiffness, nb, "bending_stiffness");
  check(rm.twist_stiffness, nb, "twist_stiffness");
  check(rm.bond_area, nb, "bond_area");
  check(rm.polar_moment, nb, "polar_moment");
  check(rm.bond_radius, nb, "bond_radius");
  if (!rm.bond_cohesion.empty()) check(rm.bond_cohesion, nb, "bond_cohesion");
  if (net_.first_mirror_bar() != nb) {
    throw std::invalid_argument("bonded-particle model: a particle network has no mirror bars");
  }
  if (rm.dimension != 2 && rm.dimension != 3) {
    throw std::invalid_argument("bonded-particle model: dimension must be 2 or 3");
  }
  prun_ = std::make_unique<ParticleRun>();
  ParticleRun& p = *prun_;
  p.has_impactor = rm.impactor.has_value();
  p.impactor = static_cast<std::uint32_t>(p.has_impactor ? n - 1 : n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(rm.inertia[i] > 0.0) || !(rm.radius[i] > 0.0)) {
      throw std::invalid_argument("particle " + std::to_string(i) +
                                  " has no moment of inertia or radius");
    }
    // The impactor is not in the cell grid (its size would set the cells): see rebuild.
    if (i != p.impactor) p.max_radius = std::max(p.max_radius, rm.radius[i]);
  }
  double min_radius = p.max_radius;
  for (std::size_t i = 0; i < n; ++i) {
    if (i != p.impactor) min_radius = std::min(min_radius, rm.radius[i]);
  }
  p.skin = rm.skin > 0.0 ? rm.skin : 0.5 * min_radius;
  p.frame.assign(ParticleRun::kFrameStride * n, 0.0);
  p.bond_load.assign(ParticleRun::kBondLoadStride * n, 0.0);
  p.n0x.resize(nb);
  p.n0y.resize(nb);
  p.n0z.resize(nb);
  p.p0x.resize(nb);
  p.p0y.resize(nb);
  p.p0z.resize(nb);
  p.bond_of_pair.reserve(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const std::uint32_t i = net_.bars.node_a[b], j = net_.bars.node_b[b];
    const double dx = net_.nodes.x[j] - net_.nodes.x[i], dy = net_.nodes.y[j] - net_.nodes.y[i],
                 dz = net_.nodes.z[j] - net_.nodes.z[i];
    const double l = std::sqrt(dx * dx + dy * dy + dz * dz);
    p.n0x[b] = dx / l;
    p.n0y[b] = dy / l;
    p.n0z[b] = dz / l;
    const auto p0 = normal_to({p.n0x[b], p.n0y[b], p.n0z[b]});
    p.p0x[b] = p0[0];
    p.p0y[b] = p0[1];
    p.p0z[b] = p0[2];
    p.bond_of_pair.emplace_back(pair_key(std::min(i, j), std::max(i, j)),
                                static_cast<std::uint32_t>(b));
  }
  std::sort(p.bond_of_pair.begin(), p.bond_of_pair.end());
  p.break_mode.assign(nb, static_cast<std::uint8_t>(BondBreak::none));
  const std::size_t slabs = net_.bars.slab_count() + 1;
  p.slab_shear.assign(slabs, 0.0);
  p.slab_bending.assign(slabs, 0.0);
  p.slab_twist.assign(slabs, 0.0);
  p.slab_modes.assign(slabs, 0.0);
  p.build_wall_travel.assign(rm.walls.size(), 0.0);
  setup_particle_stress();
  for (const RigidWall& w : rm.walls) {
    const double len = std::sqrt(dot(w.normal, w.normal));
    if (!(std::abs(len - 1.0) < 1e-9)) {
      throw std::invalid_argument("wall '" + w.name + "': the normal must be a unit vector");
    }
  }

  state_->bond_dissipation.assign(nb, 0.0);
  state_->contact_key.clear();
  state_->contact_sx.clear();
  state_->contact_sy.clear();
  state_->contact_sz.clear();
  if (p.has_impactor) setup_impactor();
  if (rm.contacts) rebuild_neighbours();
}

// The impactor: unbonded last node, launched with v₀ (v_{−1/2} = v₀: no force acts before it
// touches), its launch energy booked as the run's external work (see SphereImpactor).
void BondedParticleForces::setup_impactor() {
  const BondedParticleSpec& rm = spec_;
  ParticleRun& p = *prun_;
  const std::uint32_t s = p.impactor;
  if (s == 0) throw std::invalid_argument("impactor: the model has no particle besides it");
  for (std::size_t b = 0; b < net_.bars.size(); ++b) {
    if (net_.bars.node_a[b] == s || net_.bars.node_b[b] == s) {
      throw std::invalid_argument("impactor: the last node is bonded (bar " + std::to_string(b) +
                                  ")");
    }
  }
  const V3 v0 = rm.impactor->velocity;
  const double speed = std::sqrt(dot(v0, v0));
  if (!(speed > 0.0) || !std::isfinite(speed)) {
    throw std::invalid_argument("impactor '" + rm.impactor->name +
                                "': the velocity must be a finite non-zero vector");
  }
  p.impactor_axis = scale(1.0 / speed, v0);
  p.impactor_start = {net_.nodes.x[s], net_.nodes.y[s], net_.nodes.z[s]};
  state_->vx[s] = v0[0];
  state_->vy[s] = v0[1];
  state_->vz[s] = v0[2];
  const double launch = 0.5 * net_.nodes.mass[s] * speed * speed;
  state_->integrals.external_work = launch;
  state_->integrals.max_external_work = launch;
}

// The neighbour list: every pair closer than the skin and every particle closer than the skin
// to a wall, at the current positions, sorted by key; springs carried over by key.
void BondedParticleForces::rebuild_neighbours() {
  const BondedParticleSpec& rm = spec_;
  ParticleRun& p = *prun_;
  const std::size_t n = net_.nodes.size();
  const double* x = state_->x.data();
  const double* y = state_->y.data();
  const double* z = state_->z.data();
  // The impactor (if any) is node n − 1 and stays out of the grid: the specimen is [0, ns).
  const std::size_t ns = p.has_impactor ? n - 1 : n;
  std::array<double, 3> lo{x[0], y[0], z[0]}, hi = lo;
  for (std::size_t i = 0; i < ns; ++i) {
    lo = {std::min(lo[0], x[i]), std::min(lo[1], y[i]), std::min(lo[2], z[i])};
    hi = {std::max(hi[0], x[i]), std::max(hi[1], y[i]), std::max(hi[2], z[i])};
  }
  const double reach = 2.0 * p.max_radius + p.skin;
  detail::CellGrid grid(lo, hi, reach, rm.dimension);
  for (std::uint32_t i = 0; i < ns; ++i) grid.insert(i, {x[i], y[i], z[i]});
  std::vector<ParticleContact> list;
  list.reserve(p.contacts.size() + 16);
  if (p.has_impactor) {
    // Every particle within the skin of the impactor (one O(N) pass per rebuild).
    const std::uint32_t s = p.impactor;
    for (std::uint32_t i = 0; i < s; ++i) {
      const double dx = x[s] - x[i], dy = y[s] - y[i], dz = z[s] - z[i];
      const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - rm.radius[i] - rm.radius[s];
      if (gap >= p.skin) continue;
      ParticleContact c;
      c.key = pair_key(i, s);
      c.i = i;
      c.j = s;
      list.push_back(c);
    }
  }
  for (std::uint32_t i = 0; i < ns; ++i) {
    grid.for_each_near({x[i], y[i], z[i]}, [&](std::uint32_t j) {
      if (j <= i) return;
      const double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - rm.radius[i] - rm.radius[j];
      if (gap >= p.skin) return;
      ParticleContact c;
      c.key = pair_key(i, j);
      c.i = i;
      c.j = j;
      const auto it = std::lower_bound(p.bond_of_pair.begin(), p.bond_of_pair.end(),
                                       std::make_pair(c.key, std::uint32_t{0}));
      if (it != p.bond_of_pair.end() && it->first == c.key) c.bond = it->second;
      list.push_back(c);
    });
  }
  const double t = state_->time;
  for (std::size_t w = 0; w < rm.walls.size(); ++w) {
    const RigidWall& wall = rm.walls[w];
    const double travel = wall_travel(wall, t);
    const V3 pw = add(wall.point, scale(travel, wall.velocity));
    for (std::uint32_t i = 0; i < n; ++i) {
      const double s = dot(sub({x[i], y[i], z[i]}, pw), wall.normal);
      if (s - rm.radius[i] >= p.skin) continue;
      ParticleContact c;
      c.key = (static_cast<std::uint64_t>(n + w) << 32) | i;
      c.i = i;
      c.j = static_cast<std::uint32_t>(w);
      c.wall = true;
      list.push_back(c);
    }
    p.build_wall_travel[w] = travel;
  }
  std::sort(list.begin(), list.end(),
            [](const ParticleContact& a, const ParticleContact& b) { return a.key < b.key; });
  // Springs by key from the old list (both sorted).
  std::vector<std::uint64_t> keys(list.size());
  std::vector<double> sx(list.size(), 0.0), sy(list.size(), 0.0), sz(list.size(), 0.0);
  std::size_t o = 0;
  for (std::size_t k = 0; k < list.size(); ++k) {
    keys[k] = list[k].key;
    while (o < state_->contact_key.size() && state_->contact_key[o] < keys[k]) ++o;
    if (o < state_->contact_key.size() && state_->contact_key[o] == keys[k]) {
      sx[k] = state_->contact_sx[o];
      sy[k] = state_->contact_sy[o];
      sz[k] = state_->contact_sz[o];
    }
  }
  state_->contact_key.swap(keys);
  state_->contact_sx.swap(sx);
  state_->contact_sy.swap(sy);
  state_->contact_sz.swap(sz);
  p.contacts.swap(list);
  p.live_breaks = ParticleRun::kStale;
  // A pair of particles at gap g at the build, each moved by at most δ since, is at a gap of at
  // least g − 2δ (triangle inequality): it cannot touch while g > 2δ.  The margin, 1e-9 of the
  // radii, is far above the round-off of the computed gaps (~1e-16 of the distances).  Only a
  // pair whose spring is 0 now may be skipped: a skipped pair's spring then stays 0, as the
  // screen would keep it (a pair that touched since the build had g ≤ 2δ then, and δ only
  // grows).  Walls are always screened.
  p.screen_gap.assign(p.contacts.size(), -std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < p.contacts.size(); ++k) {
    const ParticleContact& c = p.contacts[k];
    // +0.0 exactly (not −0.0): the screen would write +0.0, and a skipped spring keeps its bits.
    const auto zero = [](double v) { return v == 0.0 && !std::signbit(v); };
    if (c.wall || !zero(state_->contact_sx[k]) || !zero(state_->contact_sy[k]) ||
        !zero(state_->contact_sz[k]))
      continue;
    const double dx = x[c.j] - x[c.i], dy = y[c.j] - y[c.i], dz = z[c.j] - z[c.i];
    const double radii = rm.radius[c.i] + rm.radius[c.j];
    p.screen_gap[k] = std::sqrt(dx * dx + dy * dy + dz * dz) - radii - 1e-9 * radii;
  }
  p.moved_since_build = 0.0;
  p.moved2 = 0.0;  // the positions are the build's
  p.build_x = state_->x;
  p.build_y = state_->y;
  p.build_z = state_->z;
  ++p.builds;
}

// ParticleRun::slab_split and owned for `threads` threads.  Which thread does what changes no
// result: each slab's sums and each particle's loads are the same whoever computes them.
void BondedParticleForces::partition_bond_work(int threads) {
  ParticleRun& p = *prun_;
  const Bars& bars = net_.bars;
  const std::size_t slabs = bars.slab_count(), n = net_.nodes.size();
  const std::size_t nt = static_cast<std::size_t>(threads);
  std::vector<std::size_t> thread_of_slab(slabs, 0);
  for (std::size_t colour = 0; colour < 2; ++colour) {
    std::vector<std::size_t>& split = p.slab_split[colour];
    const std::size_t count = slabs > colour ? (slabs - colour + 1) / 2 : 0;
    std::size_t total = 0;
    for (std::size_t m = 0; m < count; ++m) {
      const std::size_t s = colour + 2 * m;
      total += bars.slab_begin[s + 1] - bars.slab_begin[s];
    }
    // Thread t starts at the first slab whose preceding bonds reach t/nt of the colour's total.
    split.assign(nt + 1, count);
    split[0] = 0;
    std::size_t before = 0, t = 1;
    for (std::size_t m = 0; m < count && t < nt; ++m) {
      while (t < nt && before * nt >= total * t) split[t++] = m;
      const std::size_t s = colour + 2 * m;
      before += bars.slab_begin[s + 1] - bars.slab_begin[s];
    }
    for (std::size_t u = 0; u < nt; ++u) {
      for (std::size_t m = split[u]; m < split[u + 1]; ++m) thread_of_slab[colour + 2 * m] = u;
    }
  }
  std::vector<std::size_t> lowest(n, slabs);
  for (std::size_t s = 0; s < slabs; ++s) {
    for (std::size_t b = bars.slab_begin[s]; b < bars.slab_begin[s + 1]; ++b) {
      lowest[bars.node_a[b]] = std::min(lowest[bars.node_a[b]], s);
      lowest[bars.node_b[b]] = std::min(lowest[bars.node_b[b]], s);
    }
  }
  // Owner per particle (one without bonds by its index), then grouped by owner in index order.
  std::vector<std::size_t> owner(n);
  for (std::size_t i = 0; i < n; ++i) {
    owner[i] = lowest[i] < slabs ? thread_of_slab[lowest[i]] : i * nt / n;
  }
  p.owned_begin.assign(nt + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++p.owned_begin[owner[i] + 1];
  for (std::size_t u = 0; u < nt; ++u) p.owned_begin[u + 1] += p.owned_begin[u];
  p.owned.resize(n);
  std::vector<std::size_t> next(p.owned_begin.begin(), p.owned_begin.end() - 1);
  for (std::size_t i = 0; i < n; ++i) p.owned[next[owner[i]]++] = static_cast<std::uint32_t>(i);
  p.partition_threads = threads;
}

// The bond loop for particles: per bond of one slab, in stored order, the normal bar (its law
// advances ε_max, as in bar_forces) and the beam modes from positions and orientations at t_n,
// softened by the bar's integrity; force and moments scattered to both particles.  Same slab
// colouring as the lattice: deterministic for any thread count.
template <bool kEnergy, bool kCommit>
void BondedParticleForces::bond_forces() {
  const BondedParticleSpec& rm = spec_;
  ParticleRun& p = *prun_;
  const Bars& bars = net_.bars;
  const std::uint32_t* na = bars.node_a.data();
  const std::uint32_t* nb = bars.node_b.data();
  const double* l0 = bars.rest_length.data();
  const double* inv_l0 = bars.inverse_rest_length.data();
  const double* ea = bars.stiffness.data();
  const double* ep = bars.peak_strain.data();
  const double* er = bars.ultimate_strain.data();
  const double kink_r = bars.kink_position, kink_psi = bars.kink_force_ratio;
  const double* ks = rm.shear_stiffness.data();
  const double* kb = rm.bending_stiffness.data();
  const double* kt = rm.twist_stiffness.data();
  const double* area = rm.bond_area.data();
  const double* polar = rm.polar_moment.data();
  const double* rb = rm.bond_radius.data();
  const bool shear_limit = std::isfinite(rm.cohesion);
  const double cohesion = rm.cohesion, tan_phi = rm.friction_tangent;
  const double* bond_cohesion = rm.bond_cohesion.empty() ? nullptr : rm.bond_cohesion.data();
  double* break_time = state_->break_time.data();
  const double now = state_->time;
  double* emax = state_->max_strain.data();
  double* f_prev = state_->bar_force.data();
  double* l_prev = state_->bar_length.data();
  double* slab_work = state_->slab_work.data();
  double* bond_diss = state_->bond_dissipation.data();
  constexpr std::size_t kLoad = ParticleRun::kBondLoadStride;
  double* frame = p.frame.data();
  double* bond_load = p.bond_load.data();
  double* fx = col_.force[0]->data();
  double* fy = col_.force[1]->data();
  double* fz = col_.force[2]->data();
  double* mx = col_.moment[0]->data();
  double* my = col_.moment[1]->data();
  double* mz = col_.moment[2]->data();
  const double* n0x = p.n0x.data();
  const double* n0y = p.n0y.data();
  const double* n0z = p.n0z.data();
  const double* p0x = p.p0x.data();
  const double* p0y = p.p0y.data();
  const double* p0z = p.p0z.data();
  const std::size_t slabs = bars.slab_count();
  const std::size_t* begin = bars.slab_begin.data();
  // Virial stress (particle_stress.hpp), only when asked for: Σ sym(r ⊗ f) per particle.
  const bool stress_on = p.stress_on;
  double* stress = p.stress.data();
  const BondLoop loop{na,
                      nb,
                      l0,
                      inv_l0,
                      ea,
                      ep,
                      er,
                      kink_r,
                      kink_psi,
                      ks,
                      kb,
                      kt,
                      area,
                      polar,
                      rb,
                      shear_limit,
                      cohesion,
                      tan_phi,
                      bond_cohesion,
                      break_time,
                      p.break_mode.data(),
                      now,
                      emax,
                      f_prev,
                      l_prev,
                      bond_diss,
                      frame,
                      bond_load,
                      n0x,
                      n0y,
                      n0z,
                      p0x,
                      p0y,
                      p0z,
                      begin,
                      stress_on,
                      stress};

  if (p.partition_threads != col_.threads) partition_bond_work(col_.threads);
  const std::size_t parts = static_cast<std::size_t>(p.partition_threads);
  const std::uint32_t* owned = p.owned.data();
  const std::size_t* owned_begin = p.owned_begin.data();
  // The frames, unless the node loop wrote them (ParticleRun::frames_current), and the virial.
  const bool write_frames = !p.frames_current;
  const FrameWriter write_frame(*state_, frame);
#pragma omp parallel num_threads(col_.threads)
  {
    // Thread tid takes the parts tid, tid + nt, …: its own one, unless the runtime gave fewer
    // threads than asked.
    const std::size_t nt = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t tid = static_cast<std::size_t>(omp_get_thread_num());
    if (write_frames || stress_on) {
      for (std::size_t t = tid; t < parts; t += nt) {
        for (std::size_t k = owned_begin[t]; k < owned_begin[t + 1]; ++k) {
          const std::uint32_t i = owned[k];
          if (write_frames) write_frame(i);
          if (stress_on)
            std::fill(stress + kStressComponents * i, stress + kStressComponents * (i + 1), 0.0);
        }
      }
#pragma omp barrier
    }
    for (std::size_t colour = 0; colour < 2; ++colour) {
      const std::size_t* split = p.slab_split[colour].data();
      for (std::size_t t = tid; t < parts; t += nt)
        for (std::size_t m = split[t]; m < split[t + 1]; ++m) {
          const std::size_t s = colour + 2 * m;
          const SlabSums sums = bond_slab<kEnergy, kCommit>(loop, s);
          const double work = sums.work;
          const std::size_t breaks = sums.breaks;
          if constexpr (kCommit) {
            slab_work[s] += work;
            if (breaks > 0) {
#pragma omp atomic
              p.bond_breaks += breaks;
            }
          }
          if constexpr (kEnergy) {
            slabs_.stored[s] = sums.stored;
            slabs_.dissipated[s] = sums.dissipated;
            slabs_.work_now[s] = slab_work[s] + (kCommit ? 0.0 : work);
            p.slab_shear[s] = sums.shear;
            p.slab_bending[s] = sums.bending;
            p.slab_twist[s] = sums.twist;
            p.slab_modes[s] = sums.modes;
          }
        }
#pragma omp barrier
    }
    // Each particle's sum starts from 0 and takes its bonds in the same order as before: fx..
    // receive the same bits as when the loop scattered into them directly.
    for (std::size_t t = tid; t < parts; t += nt)
      for (std::size_t k = owned_begin[t]; k < owned_begin[t + 1]; ++k) {
        const std::uint32_t i = owned[k];
        double* l = bond_load + kLoad * i;
        fx[i] = l[0];
        fy[i] = l[1];
        fz[i] = l[2];
        mx[i] = l[3];
        my[i] = l[4];
        mz[i] = l[5];
        std::fill(l, l + kLoad, 0.0);  // for the next evaluation (ParticleRun::bond_load)
      }
  }
  if constexpr (kEnergy) {
    // The (empty) mirror group of the lattice layout.
    slabs_.stored[slabs] = 0.0;
    slabs_.dissipated[slabs] = 0.0;
    slabs_.work_now[slabs] = slab_work[slabs];
    p.shear = p.bending = p.twist = p.modes = 0.0;
    for (std::size_t s = 0; s < slabs; ++s) {
      p.shear += p.slab_shear[s];
      p.bending += p.slab_bending[s];
      p.twist += p.slab_twist[s];
      p.modes += p.slab_modes[s];
    }
  }
}

template void BondedParticleForces::bond_forces<true, true>();
template void BondedParticleForces::bond_forces<false, true>();
template void BondedParticleForces::bond_forces<true, false>();

// Contacts and walls at t_n, serially in key order (see the header).  The tangential increment
// over [t_{n−1}, t_n] comes from the velocities v_{n−1/2}, ω_{n−1/2} at the contact point; the
// contact point sits in the middle of the overlap (lever arms r − δ/2), so a contact exerts no
// net moment on the pair and angular momentum is conserved.
void BondedParticleForces::contact_forces(bool energy, bool commit, std::size_t wall_offset) {
  const BondedParticleSpec& rm = spec_;
  ParticleRun& p = *prun_;
  const double dt = col_.dt;
  const double t = state_->time;
  const std::size_t nw = rm.walls.size();
  double* boundary_now = col_.boundary_force_now->data();
  double* fx = col_.force[0]->data();
  double* fy = col_.force[1]->data();
  double* fz = col_.force[2]->data();
  double* mx = col_.moment[0]->data();
  double* my = col_.moment[1]->data();
  double* mz = col_.moment[2]->data();
  for (std::size_t k = 0; k < 3 * nw; ++k) boundary_now[wall_offset + k] = 0.0;
  p.contact_energy = 0.0;
  p.friction_step = 0.0;
  p.wall_switch_work = 0.0;
  p.active = 0;
  if (!rm.contacts) return;
  const double* x = state_->x.data();
  const double* y = state_->y.data();
  const double* z = state_->z.data();
  const double* vx = state_->vx.data();
  const double* vy = state_->vy.data();
  const double* vz = state_->vz.data();
  const double* wx = state_->wx.data();
  const double* wy = state_->wy.data();
  const double* wz = state_->wz.data();
  const double* er = net_.bars.ultimate_strain.data();
  const double* emax = state_->max_strain.data();
  const double nu = rm.contact_poisson_ratio;
  const bool hertz = rm.contact.normal_model == ContactLaw::Normal::hertz;
  // Two-material Hertz modulus of a particle–impactor pair (SphereImpactor).
  double impactor_e_star = 0.0;
  if (p.has_impactor) {
    double inv_e = (1.0 - nu * nu) / rm.contact_young_modulus;
    const double nus = rm.impactor->poisson_ratio;
    if (rm.impactor->young_modulus > 0.0) inv_e += (1.0 - nus * nus) / rm.impactor->young_modulus;
    impactor_e_star = 1.0 / inv_e;
  }
  p.impactor_force = {0.0, 0.0, 0.0};
  // Per wall: position at t_n, mean velocity over [t_{n−1}, t_n] and how far it advanced along
  // its normal over that step.
  std::vector<V3> wall_pos(nw), wall_vel(nw);
  std::vector<double> wall_advance(nw);
  for (std::size_t w = 0; w < nw; ++w) {
    const RigidWall& wall = rm.walls[w];
    wall_pos[w] = add(wall.point, scale(wall_travel(wall, t), wall.velocity));
    const double moved = wall_travel(wall, t) - wall_travel(wall, std::max(t - dt, 0.0));
    wall_vel[w] = scale(t > 0.0 ? moved / dt : 0.0, wall.velocity);
    wall_advance[w] = moved * dot(wall.velocity, wall.normal);
  }
  if (p.live_breaks != p.bond_breaks) {
    // The candidates not joined by an intact bond, in key order (see ParticleRun::live).
    p.live.clear();
    for (std::size_t c = 0; c < p.contacts.size(); ++c) {
      const ParticleContact& ct = p.contacts[c];
      if (!ct.wall && ct.bond >= 0 && emax[ct.bond] < er[ct.bond]) continue;  // intact bond
      p.live.push_back(static_cast<std::uint32_t>(c));
    }
    p.live_breaks = p.bond_breaks;
  }
  double energy_sum = 0.0, friction_sum = 0.0, switch_sum = 0.0;
  std::size_t active = 0;
  const std::size_t live = p.live.size();
  // In parallel: which live candidates overlap at t_n (most do not: a candidate is any pair
  // within the skin), the springs of those that do not reset, and the response of those that do.
  // Each candidate reads the positions and velocities and writes only its own entries (its
  // spring, its outcome); the forces are then added to the particles and the sums taken in key
  // order, serially, as when one loop did both: the same bits whatever the thread count.
  p.touching.resize(live);
  p.outcome.resize(live);
  std::uint8_t* touching = p.touching.data();
  ContactOutcome* outcome = p.outcome.data();
  const ParticleContact* contacts = p.contacts.data();
  const double* radius = rm.radius.data();
  double* spring_x = state_->contact_sx.data();
  double* spring_y = state_->contact_sy.data();
  double* spring_z = state_->contact_sz.data();
  const std::uint32_t* live_index = p.live.data();
  const V3* walls_at = wall_pos.data();
  const double* walls_advance = wall_advance.data();
  const V3* walls_vel = wall_vel.data();
  const RigidWall* walls = rm.walls.data();
  const double* screen_gap = p.screen_gap.data();
  const double reach = 2.0 * p.moved_since_build;
  const ContactLaw base_law = rm.contact;
  const double young = rm.contact_young_modulus;
  const std::uint32_t impactor = p.impactor;
  const bool first_step = state_->step == 0;
  // Chunks, not halves: the touching candidates cluster in key order (wall contacts last).
#pragma omp parallel for num_threads(col_.threads) schedule(dynamic, 1024)
  for (std::size_t k = 0; k < live; ++k) {
    const std::uint32_t c = live_index[k];
    if (screen_gap[c] > reach) {  // apart since the build (rebuild_neighbours): spring is 0
      touching[k] = ParticleRun::kApart;
      continue;
    }
    const ParticleContact& ct = contacts[c];
    const std::uint32_t i = ct.i;
    const V3 xi{x[i], y[i], z[i]};
    V3 normal;  // from i to j (pair) or from the wall into the specimen (wall)
    double overlap, arm_i, arm_j = 0.0;
    ContactLaw law = base_law;
    V3 v_rel;
    double switch_work = 0.0;  // see the wall branch
    if (!ct.wall) {
      const std::uint32_t j = ct.j;
      const V3 d{x[j] - xi[0], y[j] - xi[1], z[j] - xi[2]};
      const double dist = std::sqrt(dot(d, d));
      overlap = radius[i] + radius[j] - dist;
      touching[k] = overlap > 0.0;
      if (overlap <= 0.0 && commit) spring_x[c] = spring_y[c] = spring_z[c] = 0.0;
      if (!touching[k]) continue;
      normal = scale(1.0 / dist, d);
      arm_i = radius[i] - 0.5 * overlap;
      arm_j = radius[j] - 0.5 * overlap;
      if (hertz) {
        const double r_star = radius[i] * radius[j] / (radius[i] + radius[j]);
        law.normal_stiffness = 4.0 / 3.0 * young / (2.0 * (1.0 - nu * nu)) * std::sqrt(r_star);
        if (j == impactor) law.normal_stiffness = 4.0 / 3.0 * impactor_e_star * std::sqrt(r_star);
      }
      // Velocity of j's contact point relative to i's.
      const V3 vj = add({vx[j], vy[j], vz[j]}, cross({wx[j], wy[j], wz[j]}, scale(-arm_j, normal)));
      const V3 vi = add({vx[i], vy[i], vz[i]}, cross({wx[i], wy[i], wz[i]}, scale(arm_i, normal)));
      v_rel = sub(vj, vi);
    } else {
      const std::size_t w = ct.j;
      normal = walls[w].normal;
      const double s = dot(sub(xi, walls_at[w]), normal);
      overlap = radius[i] - s;
      touching[k] = overlap > 0.0;
      if (overlap <= 0.0 && commit) spring_x[c] = spring_y[c] = spring_z[c] = 0.0;
      const auto wall_stiffness = [&] {
        return 4.0 / 3.0 * young / (1.0 - nu * nu) * std::sqrt(radius[i]);
      };
      // A contact that closes or opens within the step.  The wall's work over [t_{n−1}, t_n] is
      // booked by the trapezoidal rule, ½(F_{n−1} + F_n)·(p_n − p_{n−1})
      // (BondedParticleForces::advance), which assumes the force linear in time over the step; a
      // contact's normal force is zero until its overlap δ crosses 0, so over this one step it is
      // not.  With the particle and the wall moving linearly over the step, δ is linear in time
      // from δ_{n−1} to δ_n, and the exact work of the normal force F_n(δ) = dE_n/dδ on a wall
      // advancing a along its normal is  a·∫F_n dδ/(δ_n − δ_{n−1}) = a·E_n(δ_touching)/|δ_n −
      // δ_{n−1}|,  where the trapezoid booked a·½F_n(δ_touching): for the linear law the trapezoid
      // overstates it by ½F·a·(1 − θ), θ = δ_touching/|δ_n − δ_{n−1}| the touching fraction of the
      // step, up to ½F·a when the contact closes at the end of the step.  The difference is booked
      // here, so a platen meeting a particle at rest books exactly the energy the contact then
      // stores. (The tangential part keeps the trapezoid: it does no work on a wall moving along
      // its normal.  A particle moving over the step keeps its own switch error in its kinetic
      // energy, see energy_ledger.hpp.)
      if (walls_advance[w] != 0.0) {
        // δ_{n−1} = r − (x_n − Δt·v_{n−1/2} − p_{n−1})·n = δ_n − a + Δt·v_{n−1/2}·n.
        const double overlap_before =
            overlap - walls_advance[w] + dt * dot({vx[i], vy[i], vz[i]}, normal);
        if ((overlap > 0.0) != (overlap_before > 0.0)) {
          if (hertz) law.normal_stiffness = wall_stiffness();
          const double touched = std::max(overlap, overlap_before);
          switch_work =
              walls_advance[w] * (law.normal_energy(touched) / std::abs(overlap - overlap_before) -
                                  0.5 * law.normal_force(touched));
        }
      }
      if (!touching[k]) {
        if (switch_work != 0.0) {
          touching[k] = ParticleRun::kOpened;
          outcome[k].wall_switch_work = switch_work;
        }
        continue;
      }
      arm_i = s;
      if (hertz) law.normal_stiffness = wall_stiffness();
      // The particle plays j (the wall is i): its contact point relative to the wall.
      const V3 vp = add({vx[i], vy[i], vz[i]}, cross({wx[i], wy[i], wz[i]}, scale(-s, normal)));
      v_rel = sub(vp, walls_vel[w]);
    }
    const V3 spring{spring_x[c], spring_y[c], spring_z[c]};
    const double fn = law.normal_force(overlap);
    V3 du = scale(dt, v_rel);
    du = sub(du, scale(dot(du, normal), normal));
    if (first_step) du = {0.0, 0.0, 0.0};  // no interval before t_0
    const TangentialResponse tr = law.tangential(rotate_spring(spring, normal), du, fn);
    ContactOutcome& out = outcome[k];
    out.force = add(scale(fn, normal), tr.force);  // on j (pair) / on the particle (wall)
    if (!ct.wall) {
      out.arm_i = scale(arm_i, normal);
      out.arm_j = scale(-arm_j, normal);
      out.moment_j = cross(out.arm_j, tr.force);
      out.moment_i = cross(out.arm_i, scale(-1.0, tr.force));
    } else {
      out.arm_i = scale(-arm_i, normal);
      out.moment_i = cross(out.arm_i, tr.force);
    }
    out.energy = energy ? law.normal_energy(overlap) + tr.energy : 0.0;
    out.dissipated = tr.dissipated;
    out.wall_switch_work = switch_work;
    if (commit) {
      spring_x[c] = tr.spring[0];
      spring_y[c] = tr.spring[1];
      spring_z[c] = tr.spring[2];
    }
  }
  for (std::size_t k = 0; k < live; ++k) {
    if (!touching[k]) continue;
    if (touching[k] == ParticleRun::kOpened) {
      switch_sum += outcome[k].wall_switch_work;
      continue;
    }
    const ParticleContact& ct = contacts[live_index[k]];
    const ContactOutcome& out = outcome[k];
    const V3& f_on = out.force;
    const std::uint32_t i = ct.i;
    ++active;
    if (!ct.wall) {
      const std::uint32_t j = ct.j;
      fx[j] += f_on[0];
      fy[j] += f_on[1];
      fz[j] += f_on[2];
      fx[i] -= f_on[0];
      fy[i] -= f_on[1];
      fz[i] -= f_on[2];
      if (p.stress_on) {
        add_virial(p.stress.data() + kStressComponents * i, out.arm_i, scale(-1.0, f_on));
        add_virial(p.stress.data() + kStressComponents * j, out.arm_j, f_on);
      }
      mx[j] += out.moment_j[0];
      my[j] += out.moment_j[1];
      mz[j] += out.moment_j[2];
      mx[i] += out.moment_i[0];
      my[i] += out.moment_i[1];
      mz[i] += out.moment_i[2];
      if (j == p.impactor) p.impactor_force = add(p.impactor_force, f_on);
    } else {
      fx[i] += f_on[0];
      fy[i] += f_on[1];
      fz[i] += f_on[2];
      if (p.stress_on) add_virial(p.stress.data() + kStressComponents * i, out.arm_i, f_on);
      mx[i] += out.moment_i[0];
      my[i] += out.moment_i[1];
      mz[i] += out.moment_i[2];
      for (int e = 0; e < 3; ++e) boundary_now[wall_offset + 3 * ct.j + e] += f_on[e];
    }
    if (energy) energy_sum += out.energy;
    friction_sum += out.dissipated;
    switch_sum += out.wall_switch_work;
  }
  p.contact_energy = energy_sum;
  p.friction_step = friction_sum;
  p.wall_switch_work = switch_sum;
  p.active = active;
}

void BondedParticleForces::track_displacement_block(std::size_t blk, std::size_t lo,
                                                    std::size_t hi) {
  ParticleRun& p = *prun_;
  const double* px = state_->x.data();
  const double* py = state_->y.data();
  const double* pz = state_->z.data();
  const double* bx = p.build_x.data();
  const double* by = p.build_y.data();
  const double* bz = p.build_z.data();
  double moved2 = 0.0;
  for (std::size_t i = lo; i < hi; ++i) {
    const double dx = px[i] - bx[i], dy = py[i] - by[i], dz = pz[i] - bz[i];
    moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
  }
  p.block_moved2[blk] = moved2;
}

BondedParticleForces::BondedParticleForces(const Network& net, const BondedParticleSpec& spec)
    : net_(net), spec_(spec) {
  inertia_.inertia = &spec_.inertia;
  inertia_.planar = spec_.dimension == 2;
}

BondedParticleForces::~BondedParticleForces() = default;

CriticalStep BondedParticleForces::critical_step(double damping) const {
  // Rotations and contacts stiffen the particle system beyond its bars: a safe bound
  // (particle_omega_bound) instead of the bars' power iteration.
  if (spec_.inertia.size() != net_.nodes.size()) {
    throw std::invalid_argument("bonded-particle model: inertia does not match the node count");
  }
  CriticalStep cs;
  cs.omega_max = particle_omega_bound(net_.bars.node_a, net_.bars.node_b, net_.bars.stiffness,
                                      net_.bars.rest_length, net_.nodes.mass, spec_);
  const double xi = damping / (2.0 * cs.omega_max);
  cs.time_step = 2.0 / cs.omega_max * (std::sqrt(1.0 + xi * xi) - xi);
  return cs;
}

void BondedParticleForces::bind(const IntegratorColumns& columns) {
  col_ = columns;
  state_ = columns.state;
  slabs_.resize(net_.bars.slab_count() + 1);
  setup_particles();
  prun_->block_moved2.assign(columns.node_blocks, 0.0);
}

void BondedParticleForces::state_loaded() {
  prun_->frames_current = false;  // the frames are of the state before
  // The neighbour list is scratch: rebuilt at the loaded positions, springs taken by key.
  if (spec_.contacts) rebuild_neighbours();
}

bool BondedParticleForces::prepare(std::string& message) {
  if (!spec_.contacts) return true;
  // The list holds every touching pair while no particle has moved half the skin (and no wall
  // the rest of it) since it was built.
  const double t = state_->time, dt = col_.dt;
  const ParticleRun& p = *prun_;
  const double moved2 = p.moved2;  // at the current positions (track_displacement_block)
  double wall_moved = 0.0;
  for (std::size_t w = 0; w < spec_.walls.size(); ++w) {
    const RigidWall& wall = spec_.walls[w];
    const double speed =
        std::sqrt(wall.velocity[0] * wall.velocity[0] + wall.velocity[1] * wall.velocity[1] +
                  wall.velocity[2] * wall.velocity[2]);
    const double travel = wall_travel(wall, t);
    wall_moved = std::max(wall_moved, speed * std::abs(travel - p.build_wall_travel[w]));
  }
  const double moved = std::sqrt(moved2);
  if (2.0 * moved >= p.skin || moved + wall_moved >= p.skin) {
    try {
      rebuild_neighbours();
    } catch (const std::invalid_argument& e) {
      // The contact grid cannot hold the particles: they have spread over more than 1e7 cells
      // along an axis, which only a state that has run away does (a wall or impactor far
      // faster than any wave of the packing). A blow-up of the run, not a bug.
      std::ostringstream msg;
      msg << "blow-up at step " << state_->step << " (t = " << t << " s, dt = " << dt
          << " s): the particles have spread too far for the contact search (" << e.what() << ")";
      message = msg.str();
      return false;
    }
  } else {
    prun_->moved_since_build = std::max(p.moved_since_build, moved);
  }
  return true;
}

void BondedParticleForces::evaluate(bool energy, bool commit) {
  if (commit) {
    if (energy) {
      bond_forces<true, true>();
    } else {
      bond_forces<false, true>();
    }
  } else {
    bond_forces<true, false>();
  }
  contact_forces(energy, commit, col_.boundary_offset);
  finish_particle_stress(commit);
}

void BondedParticleForces::add_boundary_work(double& work) const {
  // Walls: ½(F_{n−1} + F_n)·(p_n − p_{n−1}), the force each exerts on the specimen, corrected
  // for the contacts that closed or opened within the step, whose force is not linear in time
  // over it (contact_forces).
  const double t = state_->time, dt = col_.dt;
  const std::vector<double>& before = state_->boundary_force;
  const std::vector<double>& now = *col_.boundary_force_now;
  std::size_t k = col_.boundary_offset;
  for (const RigidWall& wall : spec_.walls) {
    const double moved = wall_travel(wall, t) - wall_travel(wall, std::max(t - dt, 0.0));
    for (int e = 0; e < 3; ++e) {
      work += 0.5 * (before[k] + now[k]) * moved * wall.velocity[e];
      ++k;
    }
  }
  work += prun_->wall_switch_work;
}

double BondedParticleForces::dissipated_in_step() const {
  return prun_->friction_step;
}

void BondedParticleForces::read_gauges(Reading& reading) const {
  const double t = state_->time;
  const std::vector<double>& now = *col_.boundary_force_now;
  std::size_t kw = col_.boundary_offset;
  for (std::size_t w = 0; w < spec_.walls.size(); ++w) {
    const RigidWall& wall = spec_.walls[w];
    const double* nrm = wall.normal.data();
    reading.wall_force[w] = now[kw] * nrm[0] + now[kw + 1] * nrm[1] + now[kw + 2] * nrm[2];
    kw += 3;
    const double travel = wall_travel(wall, t);
    reading.wall_displacement[w] = travel * (wall.velocity[0] * nrm[0] + wall.velocity[1] * nrm[1] +
                                             wall.velocity[2] * nrm[2]);
  }
  if (prun_->has_impactor) {
    // Along the launch direction: the force the impactor exerts on the specimen (minus the
    // particles' force on it) and how far it has travelled.
    const ParticleRun& p = *prun_;
    const std::size_t w = spec_.walls.size(), s = p.impactor;
    const auto& a = p.impactor_axis;
    reading.wall_force[w] =
        -(p.impactor_force[0] * a[0] + p.impactor_force[1] * a[1] + p.impactor_force[2] * a[2]);
    reading.wall_displacement[w] = (state_->x[s] - p.impactor_start[0]) * a[0] +
                                   (state_->y[s] - p.impactor_start[1]) * a[1] +
                                   (state_->z[s] - p.impactor_start[2]) * a[2];
  }
}

void BondedParticleForces::node_block_moved(std::size_t blk, std::size_t lo, std::size_t hi,
                                            bool commit) {
  if (!commit) return;
  // The frames of the next bond loop (ParticleRun::frames_current), while q and x of these
  // particles are in this core's cache.
  const FrameWriter write_frame(*state_, prun_->frame.data());
  for (std::size_t i = lo; i < hi; ++i) write_frame(i);
  if (spec_.contacts) track_displacement_block(blk, lo, hi);
}

void BondedParticleForces::nodes_moved(bool commit) {
  if (!commit) return;
  ParticleRun& p = *prun_;
  p.frames_current = true;
  if (spec_.contacts) {
    // A maximum: the same whatever the order of the blocks.
    double moved2 = 0.0;
    for (double m : p.block_moved2) moved2 = std::max(moved2, m);
    p.moved2 = moved2;
  }
}

// The thread owning most of each block's particles in the bond loop (ParticleRun::owned), so a
// particle's data stays in one core's cache from one loop to the next.
std::vector<std::size_t> BondedParticleForces::node_block_threads(std::size_t blocks,
                                                                  std::size_t block_size,
                                                                  int threads) {
  ParticleRun& p = *prun_;
  const std::size_t parts = static_cast<std::size_t>(threads);
  if (p.partition_threads != threads) partition_bond_work(threads);
  std::vector<std::size_t> count(blocks * parts, 0);
  for (std::size_t u = 0; u < parts; ++u)
    for (std::size_t k = p.owned_begin[u]; k < p.owned_begin[u + 1]; ++k)
      ++count[(p.owned[k] / block_size) * parts + u];
  std::vector<std::size_t> thread_of(blocks);
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    const std::size_t* c = count.data() + blk * parts;
    thread_of[blk] = static_cast<std::size_t>(std::max_element(c, c + parts) - c);
  }
  return thread_of;
}

void BondedParticleForces::add_energies(EnergyLedger& ledger) const {
  slabs_.add_to(ledger);
  const ParticleRun& p = *prun_;
  ledger.elastic_shear = p.shear;
  ledger.elastic_bending = p.bending;
  ledger.elastic_twist = p.twist;
  ledger.contact_elastic = p.contact_energy;
  ledger.fracture_modes = p.modes;
  ledger.fracture += p.modes;
}

const std::vector<std::uint8_t>& BondedParticleForces::bond_break_modes() const {
  return prun_->break_mode;
}

std::size_t BondedParticleForces::contact_candidates() const {
  return prun_ ? prun_->contacts.size() : 0;
}
std::size_t BondedParticleForces::active_contacts() const {
  return prun_ ? prun_->active : 0;
}
std::size_t BondedParticleForces::neighbour_list_builds() const {
  return prun_ ? prun_->builds : 0;
}

const BondedParticleForces* bonded_particles(const Simulation& sim) {
  return dynamic_cast<const BondedParticleForces*>(&sim.force_model());
}
BondedParticleForces* bonded_particles(Simulation& sim) {
  return dynamic_cast<BondedParticleForces*>(&sim.force_model());
}
}  // namespace ldem
