#include "simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "bar_history.hpp"
#include "particle_run.hpp"
#include "time_step.hpp"

namespace ldem {
namespace {

// Node loops reduce in blocks of this many nodes, whatever the thread count, and the block sums
// are added in order: the ledger is bit-identical for 1 or N threads.
constexpr std::size_t kBlock = 2048;

const char* axis_name(int c) {
  return c == 0 ? "x" : (c == 1 ? "y" : "z");
}

}  // namespace

Simulation::Simulation(const Network& net, SolverSettings settings,
                       std::vector<PrescribedMotion> motions, std::vector<AppliedForce> forces,
                       std::vector<Probe> probes, int threads, const RotationalModel* rotational)
    : net_(net),
      rot_(rotational),
      settings_(settings),
      motions_(std::move(motions)),
      forces_(std::move(forces)),
      probes_(std::move(probes)),
      threads_(std::max(1, threads)) {
  check_lane_override();  // a bad LDEM_LANES stops here, before any step
  const std::size_t n = net.nodes.size(), nb = net.bars.size();
  if (n == 0) throw std::invalid_argument("the model has no nodes");
  if (net.bars.slab_count() == 0 && nb > 0) {
    throw std::logic_error("network: arrange_slabs() was not called");
  }
  // Each prescribed degree of freedom once only: two motions on one component of one node
  // would fight, and their reactions would be counted twice.
  std::vector<std::int32_t> owner(3 * n, -1);
  for (std::size_t m = 0; m < motions_.size(); ++m) {
    const PrescribedMotion& pm = motions_[m];
    if (pm.nodes.empty()) {
      throw std::invalid_argument("boundary on node set '" + pm.name + "' selects no node");
    }
    for (std::uint32_t node : pm.nodes) {
      std::int32_t& o = owner[3 * node + pm.component];
      if (o >= 0 && o != static_cast<std::int32_t>(m)) {
        throw std::invalid_argument("node " + std::to_string(node) + " component " +
                                    axis_name(pm.component) + " is prescribed by both '" +
                                    motions_[o].name + "' and '" + pm.name + "'");
      }
      o = static_cast<std::int32_t>(m);
    }
  }
  for (const AppliedForce& af : forces_) {
    if (af.nodes.empty()) {
      throw std::invalid_argument("force on node set '" + af.name + "' selects no node");
    }
  }
  for (const Probe& p : probes_) {
    if (p.nodes.empty()) throw std::invalid_argument("probe '" + p.name + "' selects no node");
  }
  if (!(settings_.damping >= 0.0)) throw std::invalid_argument("solver.damping must be >= 0");

  CriticalStep cs;
  if (rot_) {
    // Rotations and contacts stiffen the particle system beyond its bars: a safe bound
    // (particle_dynamics.hpp) instead of the bars' power iteration.
    if (rot_->inertia.size() != n) {
      throw std::invalid_argument("rotational model: inertia does not match the node count");
    }
    cs.omega_max = particle_omega_bound(net.bars.node_a, net.bars.node_b, net.bars.stiffness,
                                        net.bars.rest_length, net.nodes.mass, *rot_);
    const double xi = settings_.damping / (2.0 * cs.omega_max);
    cs.time_step = 2.0 / cs.omega_max * (std::sqrt(1.0 + xi * xi) - xi);
  } else {
    cs = ldem::critical_time_step(net, settings_.damping);
  }
  dt_crit_ = cs.time_step;
  if (settings_.time_step > 0.0) {
    if (settings_.time_step > dt_crit_) {
      std::ostringstream msg;
      msg << "solver.time_step = " << settings_.time_step << " s is above the critical time step "
          << dt_crit_ << " s of this model (largest eigenfrequency " << cs.omega_max << " rad/s)";
      throw std::invalid_argument(msg.str());
    }
    dt_ = settings_.time_step;
  } else {
    if (!(settings_.safety > 0.0 && settings_.safety <= 1.0)) {
      throw std::invalid_argument("solver.safety must lie in (0, 1]");
    }
    dt_ = settings_.safety * dt_crit_;
  }

  state_.x = net.nodes.x;
  state_.y = net.nodes.y;
  state_.z = net.nodes.z;
  state_.vx.assign(n, 0.0);
  state_.vy.assign(n, 0.0);
  state_.vz.assign(n, 0.0);
  state_.max_strain = net.initial_max_strain;
  if (net.bars.crushable()) state_.min_strain.assign(nb, 0.0);
  state_.break_time.assign(nb, -1.0);
  state_.bar_force.assign(nb, 0.0);  // the network is built unstressed
  state_.bar_length = net.bars.rest_length;
  state_.slab_work.assign(net.bars.slab_count() + 1, 0.0);  // + the mirror bars
  visit_bar_law(net.bars.law_settings, [&](const auto& law) {
    const Bars& bars = net.bars;
    for (std::size_t b = 0; b < nb; ++b) {
      const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
      const BarHistory h{state_.max_strain[b], 0.0};
      if (bar.broken(h)) state_.break_time[b] = 0.0;
      // A notch's bars start broken: their G_f·A_f was never spent in this run.
      initial_law_dissipation_ += bar.dissipated_energy(h, bars.rest_length[b]);
      runaway_floor_ += 0.5e-12 * bars.stiffness[b] * bars.peak_strain[b] * bars.peak_strain[b] *
                        bars.rest_length[b];
    }
  });
  std::size_t dofs = 0;
  for (const auto& m : motions_) dofs += m.nodes.size();
  for (const auto& f : forces_) dofs += f.nodes.size();
  if (rot_) dofs += 3 * rot_->walls.size();  // the force of each wall on the specimen
  state_.boundary_force.assign(dofs, 0.0);
  boundary_force_now_.assign(dofs, 0.0);

  inv_mass_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(net.nodes.mass[i] > 0.0)) {
      throw std::invalid_argument("node " + std::to_string(i) + " has no mass");
    }
    inv_mass_[i] = 1.0 / net.nodes.mass[i];
  }
  fx_.assign(n, 0.0);
  fy_.assign(n, 0.0);
  fz_.assign(n, 0.0);
  vnx_.assign(n, 0.0);
  vny_.assign(n, 0.0);
  vnz_.assign(n, 0.0);
  slab_stored_.assign(net.bars.slab_count() + 1, 0.0);
  slab_dissipated_.assign(net.bars.slab_count() + 1, 0.0);
  slab_work_now_.assign(net.bars.slab_count() + 1, 0.0);
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  block_kinetic_.assign(blocks, 0.0);
  block_old2_.assign(blocks, 0.0);
  block_new2_.assign(blocks, 0.0);
  block_bad_.assign(blocks, 0);
  reading_.reaction.assign(motions_.size(), 0.0);
  reading_.displacement.assign(motions_.size() + 3 * probes_.size(), 0.0);
  if (rot_) {
    setup_particles();
    prun_->block_rot_old2.assign(blocks, 0.0);
    prun_->block_rot_cross.assign(blocks, 0.0);
    prun_->block_rot_new2.assign(blocks, 0.0);
    prun_->block_moved2.assign(blocks, 0.0);
    // One more "wall" column for the impactor (its force on the specimen, its travel).
    const std::size_t gauges = rot_->walls.size() + (rot_->impactor ? 1 : 0);
    reading_.wall_force.assign(gauges, 0.0);
    reading_.wall_displacement.assign(gauges, 0.0);
  }
}

Simulation::~Simulation() = default;

void Simulation::load_state(State s) {
  if (s.x.size() != state_.x.size() || s.vx.size() != state_.vx.size() ||
      s.max_strain.size() != state_.max_strain.size() ||
      s.min_strain.size() != state_.min_strain.size() ||
      s.break_time.size() != state_.break_time.size() ||
      s.boundary_force.size() != state_.boundary_force.size() ||
      s.bar_force.size() != state_.bar_force.size() ||
      s.bar_length.size() != state_.bar_length.size() ||
      s.slab_work.size() != state_.slab_work.size() || s.wx.size() != state_.wx.size() ||
      s.qw.size() != state_.qw.size() ||
      s.bond_dissipation.size() != state_.bond_dissipation.size() ||
      s.contact_sx.size() != s.contact_key.size()) {
    throw std::invalid_argument(
        "checkpoint does not match the model (node, bar or boundary count)");
  }
  state_ = std::move(s);
  if (prun_) prun_->frames_current = false;  // the frames are of the state before
  // The neighbour list is scratch: rebuilt at the loaded positions, springs taken by key.
  if (rot_ && rot_->contacts) rebuild_neighbours();
}

// The hot loop.  For every bar of one slab, in stored order: current length from the updated
// coordinates, engineering strain, the bar law (which updates ε_max), and the force along the
// current bar direction scattered to both ends.  No allocation, no virtual call.
template <bool kEnergy, bool kCommit, class Law>
void Simulation::bar_forces(const Law& law) {
  constexpr bool kMinStrain = Law::kMinStrain;  // the law keeps ε_min (compressive failure)
  const Bars& bars = net_.bars;
  const std::uint32_t* na = bars.node_a.data();
  const std::uint32_t* nb = bars.node_b.data();
  const double* l0 = bars.rest_length.data();
  const double* inv_l0 = bars.inverse_rest_length.data();
  double* break_time = state_.break_time.data();
  const double now = state_.time;
  const double* ea = bars.stiffness.data();
  const double* ep = bars.peak_strain.data();
  const double* er = bars.ultimate_strain.data();
  double* emax = state_.max_strain.data();
  double* emin = state_.min_strain.data();  // kMinStrain only
  double* f_prev = state_.bar_force.data();
  double* l_prev = state_.bar_length.data();
  double* slab_work = state_.slab_work.data();
  const double* x = state_.x.data();
  const double* y = state_.y.data();
  const double* z = state_.z.data();
  double* fx = fx_.data();
  double* fy = fy_.data();
  double* fz = fz_.data();
  const std::size_t slabs = bars.slab_count();
  const std::size_t* begin = bars.slab_begin.data();
  const std::size_t n = fx_.size();

  // One bar at its current length: the law (which advances its history), the work done on it
  // over the last step (trapezoidal, like the integrator's own balance), the committed history
  // and break time, and its energies.  Returns the axial force.  Both bar loops below use it.
  struct Sums {
    double stored = 0.0, dissipated = 0.0, work = 0.0;
  };
  const auto bar_update = [=](std::size_t b, double length, Sums& sums) {
    const double strain = length * inv_l0[b] - 1.0;
    const auto bar = law.at(ea[b], ep[b], er[b]);
    BarHistory history{emax[b], 0.0};
    if constexpr (kMinStrain) history.min_strain = emin[b];
    const double force = bar.force(strain, history);
    sums.work += 0.5 * (f_prev[b] + force) * (length - l_prev[b]);
    if constexpr (kCommit) {
      // The step at which a bar breaks, stamped here (rarely taken, so well predicted).
      if (history.max_strain >= er[b] && emax[b] < er[b]) break_time[b] = now;
      emax[b] = history.max_strain;
      if constexpr (kMinStrain) emin[b] = history.min_strain;
      f_prev[b] = force;
      l_prev[b] = length;
    }
    if constexpr (kEnergy) {
      sums.stored += bar.stored_energy(strain, history, l0[b]);
      sums.dissipated += bar.dissipated_energy(history, l0[b]);
    }
    return force;
  };
  // The sums of one group of bars (a slab, or the mirror bars as group `slabs`).
  const auto close_group = [&](std::size_t g, const Sums& sums) {
    if constexpr (kCommit) slab_work[g] += sums.work;
    if constexpr (kEnergy) {
      slab_stored_[g] = sums.stored;
      slab_dissipated_[g] = sums.dissipated;
      slab_work_now_[g] = slab_work[g] + (kCommit ? 0.0 : sums.work);
    }
  };

#pragma omp parallel num_threads(threads_)
  {
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      fx[i] = 0.0;
      fy[i] = 0.0;
      fz[i] = 0.0;
    }
    for (std::size_t colour = 0; colour < 2; ++colour) {
      // Slabs of one colour share no node: no two threads write the same node.
#pragma omp for schedule(dynamic, 1)
      for (std::size_t s = colour; s < slabs; s += 2) {
        Sums sums;
        for (std::size_t b = begin[s]; b < begin[s + 1]; ++b) {
          const std::uint32_t a = na[b], c = nb[b];
          const double dx = x[c] - x[a], dy = y[c] - y[a], dz = z[c] - z[a];
          const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
          const double scale = bar_update(b, length, sums) / length;
          fx[a] += scale * dx;
          fy[a] += scale * dy;
          fz[a] += scale * dz;
          fx[c] -= scale * dx;
          fy[c] -= scale * dy;
          fz[c] -= scale * dz;
        }
        close_group(s, sums);
      }
    }
    // Mirror bars (few: one per module face on a symmetry plane), after both colours, serially
    // and in stored order.  Length = distance of the node to its plane; the force acts along the
    // plane normal (see network.hpp).
#pragma omp single
    {
      const std::size_t first = net_.first_mirror_bar(), last = bars.size();
      const double* comps[3] = {x, y, z};
      double* forces[3] = {fx, fy, fz};
      Sums sums;
      for (std::size_t b = first; b < last; ++b) {
        const std::uint32_t a = na[b];
        const int axis = net_.mirror_axis[b - first];
        const double offset = comps[axis][a] - net_.mirror_plane[b - first];
        const double force = bar_update(b, std::abs(offset), sums);
        forces[axis][a] -= offset >= 0.0 ? force : -force;  // tension pulls toward the plane
      }
      close_group(slabs, sums);
    }
  }
}

bool Simulation::step(bool record) {
  return advance(record, true);
}

void Simulation::measure() {
  advance(true, false);
}

void Simulation::assign_node_blocks() {
  const std::size_t blocks = block_kinetic_.size(), parts = static_cast<std::size_t>(threads_);
  std::vector<std::size_t> thread_of(blocks);
  for (std::size_t blk = 0; blk < blocks; ++blk) thread_of[blk] = blk * parts / blocks;
  if (rot_) {
    ParticleRun& p = *prun_;
    if (p.partition_threads != threads_) partition_bond_work(threads_);
    std::vector<std::size_t> count(blocks * parts, 0);
    for (std::size_t u = 0; u < parts; ++u)
      for (std::size_t k = p.owned_begin[u]; k < p.owned_begin[u + 1]; ++k)
        ++count[(p.owned[k] / kBlock) * parts + u];
    for (std::size_t blk = 0; blk < blocks; ++blk) {
      const std::size_t* c = count.data() + blk * parts;
      thread_of[blk] = static_cast<std::size_t>(std::max_element(c, c + parts) - c);
    }
  }
  node_block_begin_.assign(parts + 1, 0);
  for (std::size_t blk = 0; blk < blocks; ++blk) ++node_block_begin_[thread_of[blk] + 1];
  for (std::size_t u = 0; u < parts; ++u) node_block_begin_[u + 1] += node_block_begin_[u];
  node_blocks_.resize(blocks);
  std::vector<std::size_t> next(node_block_begin_.begin(), node_block_begin_.end() - 1);
  for (std::size_t blk = 0; blk < blocks; ++blk) node_blocks_[next[thread_of[blk]]++] = blk;
}

bool Simulation::advance(bool record, bool commit) {
  const std::size_t n = fx_.size();
  const double t = state_.time;
  const double dt = dt_;
  const double c = settings_.damping;
  const double keep = 1.0 - 0.5 * c * dt;              // (1 − D_f·Δt/2)
  const double inv_gain = 1.0 / (1.0 + 0.5 * c * dt);  // 1/(1 + D_f·Δt/2)

  // The bar states (ε_max, last force and length) advance only when the step is committed:
  // measure() leaves the state exactly as it was.
  if (rot_) {
    if (rot_->contacts) {
      // The list holds every touching pair while no particle has moved half the skin (and no
      // wall the rest of it) since it was built.
      const ParticleRun& p = *prun_;
      const double moved2 = p.moved2;  // at the current positions (track_displacement_block)
      double wall_moved = 0.0;
      for (std::size_t w = 0; w < rot_->walls.size(); ++w) {
        const RigidWall& wall = rot_->walls[w];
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
          // The contact grid cannot hold the particles: they have spread over more than 1e7
          // cells along an axis, which only a state that has run away does (a wall or impactor
          // far faster than any wave of the packing). A blow-up of the run, not a bug.
          std::ostringstream msg;
          msg << "blow-up at step " << state_.step << " (t = " << t << " s, dt = " << dt
              << " s): the particles have spread too far for the contact search (" << e.what()
              << ")";
          blowup_ = msg.str();
          return false;
        }
      } else {
        prun_->moved_since_build = std::max(p.moved_since_build, moved);
      }
    }
    if (commit) {
      if (record) {
        bond_forces<true, true>();
      } else {
        bond_forces<false, true>();
      }
    } else {
      bond_forces<true, false>();
    }
    std::size_t offset = 0;
    for (const auto& m : motions_) offset += m.nodes.size();
    for (const auto& f : forces_) offset += f.nodes.size();
    contact_forces(record || !commit, commit, offset);
    finish_particle_stress(commit);
  } else {
    // The network's law, chosen here once per step: bar_forces is compiled for its kernel.
    visit_bar_law(net_.bars.law_settings, [&](const auto& law) {
      if (commit) {
        if (record) {
          bar_forces<true, true>(law);
        } else {
          bar_forces<false, true>(law);
        }
      } else {
        bar_forces<true, false>(law);
      }
    });
  }

  // Applied forces at t_n.
  std::size_t k = 0;
  for (const auto& m : motions_) k += m.nodes.size();
  for (const AppliedForce& af : forces_) {
    const double per_node =
        af.total * ramp_factor(t, af.ramp_time) / static_cast<double>(af.nodes.size());
    std::vector<double>& f = af.component == 0 ? fx_ : (af.component == 1 ? fy_ : fz_);
    for (std::uint32_t node : af.nodes) {
      f[node] += per_node;
      boundary_force_now_[k++] = per_node;
    }
  }

  // Free velocity update v_{n+1/2} for every node and component; fixed components stay at rest.
  const double* im = inv_mass_.data();
  double* comps_v[3] = {state_.vx.data(), state_.vy.data(), state_.vz.data()};
  double* comps_vn[3] = {vnx_.data(), vny_.data(), vnz_.data()};
  const double* comps_f[3] = {fx_.data(), fy_.data(), fz_.data()};
  if (node_block_begin_.size() != static_cast<std::size_t>(threads_) + 1) assign_node_blocks();
  const std::size_t blocks = block_kinetic_.size();
  const std::size_t* node_blocks = node_blocks_.data();
  const std::size_t* node_block_begin = node_block_begin_.data();
  const std::size_t parts = static_cast<std::size_t>(threads_);
  const bool* fixed = settings_.fixed_component.data();
  // Nodes [lo, hi), component by component.
  const auto free_velocity = [&](std::size_t lo, std::size_t hi) {
    for (int d = 0; d < 3; ++d) {
      const double* v = comps_v[d];
      double* vn = comps_vn[d];
      const double* f = comps_f[d];
      if (fixed[d]) {
        for (std::size_t i = lo; i < hi; ++i) vn[i] = 0.0;
      } else {
        for (std::size_t i = lo; i < hi; ++i) vn[i] = (keep * v[i] + dt * im[i] * f[i]) * inv_gain;
      }
    }
  };
  // Inside a parallel region: f(blk, lo, hi) for each block of the calling thread.  Thread tid
  // takes the parts tid, tid + nt, …: its own one, unless the runtime gave fewer threads than
  // asked.
  const auto for_own_blocks = [&](const auto& f) {
    const std::size_t nt = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t tid = static_cast<std::size_t>(omp_get_thread_num());
    for (std::size_t u = tid; u < parts; u += nt) {
      for (std::size_t q = node_block_begin[u]; q < node_block_begin[u + 1]; ++q) {
        const std::size_t blk = node_blocks[q], lo = blk * kBlock;
        f(blk, lo, std::min(n, lo + kBlock));
      }
    }
  };
  // Without prescribed motions nothing reads v_{n+1/2} before the node loop, which then computes
  // it block by block (one pass over the nodes and one parallel region fewer).
  const bool velocity_in_node_loop = motions_.empty();
  if (!velocity_in_node_loop) {
#pragma omp parallel num_threads(threads_)
    for_own_blocks([&](std::size_t, std::size_t lo, std::size_t hi) { free_velocity(lo, hi); });
  }

  // Prescribed motions: impose v_{n+1/2}; the reaction is the force that produced it.
  k = 0;
  const double t_half = t + 0.5 * dt, t_next = t + dt;
  const double* ref[3] = {net_.nodes.x.data(), net_.nodes.y.data(), net_.nodes.z.data()};
  const double* pos[3] = {state_.x.data(), state_.y.data(), state_.z.data()};
  for (std::size_t m = 0; m < motions_.size(); ++m) {
    const PrescribedMotion& pm = motions_[m];
    double* vn = comps_vn[pm.component];
    double sum = 0.0;
    for (std::uint32_t node : pm.nodes) {
      double target;
      if (pm.kind == PrescribedMotion::Kind::velocity) {
        target = pm.value * ramp_factor(t_half, pm.ramp_time);
      } else {
        const double u_next = pm.value * ramp_factor(t_next, pm.ramp_time);
        target = (ref[pm.component][node] + u_next - pos[pm.component][node]) / dt;
      }
      const double reaction = net_.nodes.mass[node] * (target - vn[node]) / (dt * inv_gain);
      vn[node] = target;
      boundary_force_now_[k++] = reaction;
      sum += reaction;
    }
    if (record) reading_.reaction[m] = sum;
  }

  // External work over [t_{n−1}, t_n], trapezoidal: ½(P_{n−1} + P_n)·Δx_{n−1/2}.
  double work = 0.0;
  k = 0;
  auto add_work = [&](const std::vector<std::uint32_t>& nodes, int comp) {
    const double* v = comps_v[comp];
    for (std::uint32_t node : nodes) {
      work += 0.5 * (state_.boundary_force[k] + boundary_force_now_[k]) * dt * v[node];
      ++k;
    }
  };
  for (const auto& m : motions_) add_work(m.nodes, m.component);
  for (const auto& f : forces_) add_work(f.nodes, f.component);
  if (rot_) {
    // Walls: ½(F_{n−1} + F_n)·(p_n − p_{n−1}), the force each exerts on the specimen, corrected
    // for the contacts that closed or opened within the step, whose force is not linear in time
    // over it (contact_forces).
    for (const RigidWall& wall : rot_->walls) {
      const double moved = wall_travel(wall, t) - wall_travel(wall, std::max(t - dt, 0.0));
      for (int e = 0; e < 3; ++e) {
        work +=
            0.5 * (state_.boundary_force[k] + boundary_force_now_[k]) * moved * wall.velocity[e];
        ++k;
      }
    }
    work += prun_->wall_switch_work;
  }

  // Gauge readings at t_n, before the positions move on to t_{n+1}.
  if (record) {
    reading_.time = t;
    std::size_t col = 0;
    for (const auto& m : motions_) {
      double sum = 0.0;
      for (std::uint32_t node : m.nodes) sum += pos[m.component][node] - ref[m.component][node];
      reading_.displacement[col++] = sum / static_cast<double>(m.nodes.size());
    }
    for (const auto& p : probes_) {
      for (int d = 0; d < 3; ++d) {
        double sum = 0.0;
        for (std::uint32_t node : p.nodes) sum += pos[d][node] - ref[d][node];
        reading_.displacement[col++] = sum / static_cast<double>(p.nodes.size());
      }
    }
    if (rot_) {
      std::size_t kw = k - 3 * rot_->walls.size();
      for (std::size_t w = 0; w < rot_->walls.size(); ++w) {
        const RigidWall& wall = rot_->walls[w];
        const double* nrm = wall.normal.data();
        reading_.wall_force[w] = boundary_force_now_[kw] * nrm[0] +
                                 boundary_force_now_[kw + 1] * nrm[1] +
                                 boundary_force_now_[kw + 2] * nrm[2];
        kw += 3;
        const double travel = wall_travel(wall, t);
        reading_.wall_displacement[w] =
            travel *
            (wall.velocity[0] * nrm[0] + wall.velocity[1] * nrm[1] + wall.velocity[2] * nrm[2]);
      }
      if (prun_->has_impactor) {
        // Along the launch direction: the force the impactor exerts on the specimen (minus
        // the particles' force on it) and how far it has travelled.
        const ParticleRun& p = *prun_;
        const std::size_t w = rot_->walls.size(), s = p.impactor;
        const auto& a = p.impactor_axis;
        reading_.wall_force[w] =
            -(p.impactor_force[0] * a[0] + p.impactor_force[1] * a[1] + p.impactor_force[2] * a[2]);
        reading_.wall_displacement[w] = (state_.x[s] - p.impactor_start[0]) * a[0] +
                                        (state_.y[s] - p.impactor_start[1]) * a[1] +
                                        (state_.z[s] - p.impactor_start[2]) * a[2];
      }
    }
  }

  // Node loop: positions, the velocity products the ledger needs, finiteness.  Fixed blocks,
  // summed in order below.
  //
  // Why these products: for central differences,  T_n = ½·v_{n−1/2}·M·v_{n+1/2}  together with the
  // trapezoidal external work and  U(x_n)  closes the energy balance exactly for a linear
  // network, and the damping work over [t_n, t_{n+1}] is exactly
  //   ½·D_f·Δt·v_{n+1/2}·M·(v_n + v_{n+1}),  v_n = ½(v_{n−1/2} + v_{n+1/2}).
  // So the ledger's error measures only what is not linear (fracture, large rotations).
  const double* mass = net_.nodes.mass.data();
  double* px = state_.x.data();
  double* py = state_.y.data();
  double* pz = state_.z.data();
  const double* vx = state_.vx.data();
  const double* vy = state_.vy.data();
  const double* vz = state_.vz.data();
  const double* nx = vnx_.data();
  const double* ny = vny_.data();
  const double* nz = vnz_.data();
  const bool rotating = rot_ != nullptr;
  const bool tracking = rotating && rot_->contacts;  // the neighbour list's skin check
#pragma omp parallel num_threads(threads_)
  for_own_blocks([&](std::size_t blk, std::size_t lo, std::size_t hi) {
    if (velocity_in_node_loop) free_velocity(lo, hi);
    double old2 = 0.0, cross = 0.0, new2 = 0.0;  // Σ m|v−|², Σ m v−·v+, Σ m|v+|²
    int bad = 0;
    for (std::size_t i = lo; i < hi; ++i) {
      old2 += mass[i] * (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]);
      cross += mass[i] * (vx[i] * nx[i] + vy[i] * ny[i] + vz[i] * nz[i]);
      new2 += mass[i] * (nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i]);
      if (commit) {
        px[i] += dt * nx[i];
        py[i] += dt * ny[i];
        pz[i] += dt * nz[i];
      }
      bad |= !std::isfinite(nx[i] + ny[i] + nz[i]);
    }
    block_old2_[blk] = old2;
    block_kinetic_[blk] = cross;
    block_new2_[blk] = new2;
    block_bad_[blk] = bad;
    if (rotating) advance_rotation_block(blk, lo, hi, commit);
    if (tracking && commit) track_displacement_block(blk, lo, hi);
  });
  if (rotating) sum_rotation_blocks();
  if (rotating && commit) prun_->frames_current = true;
  if (tracking && commit) {
    // A maximum: the same whatever the order of the blocks.
    double moved2 = 0.0;
    for (std::size_t blk = 0; blk < blocks; ++blk)
      moved2 = std::max(moved2, prun_->block_moved2[blk]);
    prun_->moved2 = moved2;
  }
  double old2 = 0.0, cross = 0.0, new2 = 0.0;
  bool bad = false;
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    old2 += block_old2_[blk];
    cross += block_kinetic_[blk];
    new2 += block_new2_[blk];
    bad = bad || block_bad_[blk] != 0;
  }
  if (rot_ && !std::isfinite(prun_->rot_new2)) bad = true;
  if (bad) {
    std::size_t first = 0;
    while (first < n && std::isfinite(vnx_[first] + vny_[first] + vnz_[first])) ++first;
    if (first == n) first = 0;  // a non-finite spin: named by the node loop below
    if (rot_) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(prun_->wnx[i] + prun_->wny[i] + prun_->wnz[i] + vnx_[i] + vny_[i] +
                           vnz_[i])) {
          first = i;
          break;
        }
      }
    }
    std::ostringstream msg;
    msg << "blow-up at step " << state_.step << " (t = " << t << " s, dt = " << dt
        << " s): non-finite velocity at node " << first << " (reference position "
        << net_.nodes.x[first] << ", " << net_.nodes.y[first] << ", " << net_.nodes.z[first]
        << " m)";
    blowup_ = msg.str();
    return false;
  }
  EnergyIntegrals integ = state_.integrals;
  // The run starts at t_0: no interval [t_{−1}, t_0] is booked, whatever v_{−1/2} a restart or a
  // test loaded.
  const double booked = state_.step > 0 ? 1.0 : 0.0;
  integ.external_work += booked * work;
  // Damping over [t_{n−1}, t_n]: the half computed last step (v_{n−1/2}·M·v_{n−1}) plus
  // v_{n−1/2}·M·v_n from this one.
  integ.damping += booked * 0.5 * c * dt * (integ.damping_power + 0.5 * (old2 + cross));
  integ.damping_power = 0.5 * (cross + new2);  // v_{n+1/2}·M·v_n, for the next step
  if (rot_) {
    const ParticleRun& p = *prun_;
    integ.rotational_damping +=
        booked * 0.5 * c * dt * (integ.rotational_damping_power + 0.5 * (p.rot_old2 + p.rot_cross));
    integ.rotational_damping_power = 0.5 * (p.rot_cross + p.rot_new2);
    integ.friction += p.friction_step;
  }
  integ.max_external_work = std::max(integ.max_external_work, std::abs(integ.external_work));

  if (record) {
    ledger_.time = t;
    ledger_.external_work = integ.external_work;
    ledger_.kinetic = 0.5 * cross;
    double stored = 0.0, bar_work = 0.0;
    for (std::size_t s = 0; s < slab_stored_.size(); ++s) {
      stored += slab_stored_[s];
      bar_work += slab_work_now_[s];
    }
    ledger_.elastic = stored;
    // Fracture dissipation: work done on the bars minus what they store.  The law's
    // own dissipated_energy(ε_max) is the same to O(Δt²) and is kept per bar for post-processing.
    ledger_.fracture = bar_work - stored;
    double law_dissipation = 0.0;
    for (double d : slab_dissipated_) law_dissipation += d;
    ledger_.fracture_law = law_dissipation - initial_law_dissipation_;
    ledger_.damping = integ.damping;
    ledger_.max_external_work = integ.max_external_work;
    if (rot_) {
      const ParticleRun& p = *prun_;
      ledger_.rotational_kinetic = 0.5 * p.rot_cross;
      ledger_.elastic_shear = p.shear;
      ledger_.elastic_bending = p.bending;
      ledger_.elastic_twist = p.twist;
      ledger_.contact_elastic = p.contact_energy;
      ledger_.rotational_damping = integ.rotational_damping;
      ledger_.friction = integ.friction;
      ledger_.fracture_modes = p.modes;
      ledger_.fracture += p.modes;
    }
  }
  if (!commit) return true;

  state_.integrals = integ;
  state_.boundary_force.swap(boundary_force_now_);
  state_.vx.swap(vnx_);
  state_.vy.swap(vny_);
  state_.vz.swap(vnz_);
  if (rot_) {
    state_.wx.swap(prun_->wnx);
    state_.wy.swap(prun_->wny);
    state_.wz.swap(prun_->wnz);
  }
  ++state_.step;
  state_.time = static_cast<double>(state_.step) * dt;
  return true;
}

std::size_t Simulation::scan_broken_bars() {
  std::size_t found = 0;
  const Bars& bars = net_.bars;
  for (std::size_t b = 0; b < bars.size(); ++b) {
    if (state_.break_time[b] < 0.0 && state_.max_strain[b] >= bars.ultimate_strain[b]) {
      state_.break_time[b] = state_.time;
      ++found;
    }
  }
  return found;
}

std::size_t Simulation::broken_bar_count() const {
  std::size_t count = 0;
  for (std::size_t b = 0; b < net_.bars.size(); ++b) {
    count += state_.max_strain[b] >= net_.bars.ultimate_strain[b];
  }
  return count;
}

std::size_t Simulation::crushed_bar_count() const {
  return count_crushed_bars(net_.bars, state_);
}

std::vector<double> Simulation::bar_damage() const {
  return bar_law_damage(net_.bars, state_);
}

}  // namespace ldem
