#include "simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "bar_history.hpp"
#include "bar_lanes.hpp"
#include "bar_runs.hpp"
#include "decomposition.hpp"
#include "lanes.hpp"
#include "rotation_step.hpp"
#include "time_step.hpp"

namespace ldem {
namespace {

// Adds the wall time of its scope to `total` (the exchanges of a distributed run).
class ScopedSeconds {
 public:
  explicit ScopedSeconds(double& total) : total_(total) {}
  ~ScopedSeconds() {
    total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  ScopedSeconds(const ScopedSeconds&) = delete;
  ScopedSeconds& operator=(const ScopedSeconds&) = delete;

 private:
  double& total_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// Node loops reduce in blocks of this many nodes, whatever the thread count, and the block sums
// are added in order: the ledger is bit-identical for 1 or N threads.
constexpr std::size_t kBlock = Simulation::kNodeBlock;

const char* axis_name(int c) {
  return c == 0 ? "x" : (c == 1 ? "y" : "z");
}

// The lattice bars as a force model: the bar loop (bar_forces below) in the slab colouring, the
// mirror bars after it, and the per-slab sums of the ledger.  It works on the Simulation's own
// columns, taken by reference when the Simulation builds it.
class LatticeBarForces final : public ForceModel {
 public:
  LatticeBarForces(const Network& net, State& state, std::vector<double>& fx,
                   std::vector<double>& fy, std::vector<double>& fz, const int& threads,
                   SolverSettings::BarKernel kernel)
      : net_(net), state_(state), fx_(fx), fy_(fy), fz_(fz), threads_(threads) {
    if (kernel != SolverSettings::BarKernel::reference) runs_ = BarRuns::from(net);
    lanes_ = kernel == SolverSettings::BarKernel::implicit_lanes;
  }
  [[nodiscard]] CriticalStep critical_step(double damping) const override {
    return ldem::critical_time_step(net_, damping);
  }
  void bind(const IntegratorColumns&) override { slabs_.resize(net_.bars.slab_count() + 1); }
  void evaluate(bool energy, bool commit) override;
  void add_energies(EnergyLedger& ledger) const override { slabs_.add_to(ledger); }
  // Distributed runs: the slabs this rank computes, and the sharing of the slab partials.  Only
  // the forces of the nodes these slabs' bars reach and of the owned nodes [own_lo, own_end) are
  // zeroed before the bar loop: no other node's force is read (a gauge node's comes from its
  // owner, Simulation::share_gauge_forces).
  // The mirror bars computed are `mirror_bars` (ascending); only those of owned nodes add
  // their force (decomposition.hpp).
  void compute_slabs(std::size_t lo, std::size_t end, std::size_t own_lo, std::size_t own_end,
                     const std::vector<std::uint32_t>& mirror_bars) {
    slab_lo_ = lo;
    slab_end_ = end;
    mirror_bars_ = &mirror_bars;
    own_lo_ = own_lo;
    own_end_ = own_end;
    const Bars& bars = net_.bars;
    zero_lo_ = own_lo;
    zero_end_ = own_end;
    for (std::size_t b = bars.slab_begin[lo]; b < bars.slab_begin[end]; ++b) {
      zero_lo_ = std::min<std::size_t>(zero_lo_, std::min(bars.node_a[b], bars.node_b[b]));
      zero_end_ = std::max<std::size_t>(zero_end_, std::max(bars.node_a[b], bars.node_b[b]) + 1);
    }
  }
  void share_slab_energies(const Decomposition& part, Communicator& comm);

 private:
  // F = −F_int(x_n) into f_; energies per slab when kEnergy.  Law: the kernel of the network's
  // bar law (constitutive/law_registry.hpp, visit_bar_law).
  template <bool kEnergy, bool kCommit, class Law>
  void bar_forces(const Law& law);
  const Network& net_;
  BarRuns runs_;        // empty: the explicit connectivity (SolverSettings::BarKernel)
  bool lanes_ = false;  // implicit_lanes
  State& state_;
  std::vector<double>&fx_, &fy_, &fz_;
  const int& threads_;
  std::size_t slab_lo_ = 0, slab_end_ = std::numeric_limits<std::size_t>::max();
  std::size_t zero_lo_ = 0, zero_end_ = std::numeric_limits<std::size_t>::max();  // nodes
  std::size_t own_lo_ = 0, own_end_ = std::numeric_limits<std::size_t>::max();    // nodes
  const std::vector<std::uint32_t>* mirror_bars_ = nullptr;  // nullptr: every mirror bar
  std::vector<double> slab_buffer_;
  std::vector<int> slab_counts_, slab_displs_;  // per rank, in doubles (share_slab_energies)
  SlabEnergies slabs_;
  std::vector<double>& slab_stored_ = slabs_.stored;
  std::vector<double>& slab_dissipated_ = slabs_.dissipated;
  std::vector<double>& slab_work_now_ = slabs_.work_now;
};

}  // namespace

Simulation::Simulation(const Network& net, SolverSettings settings,
                       std::vector<PrescribedMotion> motions, std::vector<AppliedForce> forces,
                       std::vector<Probe> probes, int threads, std::unique_ptr<ForceModel> model)
    : net_(net),
      model_(std::move(model)),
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

  if (!model_) {
    model_ = std::make_unique<LatticeBarForces>(net_, state_, fx_, fy_, fz_, threads_,
                                                settings_.bar_kernel);
    lattice_ = model_.get();
  }
  rotations_ = model_->rotations();
  const CriticalStep cs = model_->critical_step(settings_.damping);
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
  dofs += model_->boundary_dofs();  // e.g. the force of each wall on the specimen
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
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  block_kinetic_.assign(blocks, 0.0);
  block_old2_.assign(blocks, 0.0);
  block_new2_.assign(blocks, 0.0);
  block_bad_.assign(blocks, 0);
  reading_.reaction.assign(motions_.size(), 0.0);
  reading_.displacement.assign(motions_.size() + 3 * probes_.size(), 0.0);
  if (rotations_) {
    // ω_{−1/2} = 0 and q_0 = 1: the reference orientation.
    if (rotations_->inertia->size() != n) {
      throw std::invalid_argument("bonded-particle model: inertia does not match the node count");
    }
    inv_inertia_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      // (1/I of a node without inertia is checked, and refused, by the model's bind.)
      const double inertia = (*rotations_->inertia)[i];
      inv_inertia_[i] = inertia > 0.0 ? 1.0 / inertia : 0.0;
    }
    for (auto* v : {&wnx_, &wny_, &wnz_, &mx_, &my_, &mz_}) v->assign(n, 0.0);
    state_.wx.assign(n, 0.0);
    state_.wy.assign(n, 0.0);
    state_.wz.assign(n, 0.0);
    state_.qw.assign(n, 1.0);
    state_.qx.assign(n, 0.0);
    state_.qy.assign(n, 0.0);
    state_.qz.assign(n, 0.0);
    block_rot_old2_.assign(blocks, 0.0);
    block_rot_cross_.assign(blocks, 0.0);
    block_rot_new2_.assign(blocks, 0.0);
  }
  IntegratorColumns columns;
  columns.state = &state_;
  columns.force[0] = &fx_;
  columns.force[1] = &fy_;
  columns.force[2] = &fz_;
  if (rotations_) {
    columns.moment[0] = &mx_;
    columns.moment[1] = &my_;
    columns.moment[2] = &mz_;
  }
  columns.boundary_force_now = &boundary_force_now_;
  columns.boundary_offset = dofs - model_->boundary_dofs();
  columns.dt = dt_;
  columns.damping = settings_.damping;
  columns.threads = threads_;
  columns.node_blocks = blocks;
  model_->bind(columns);
  reading_.wall_force.assign(model_->gauges(), 0.0);
  reading_.wall_displacement.assign(model_->gauges(), 0.0);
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
  model_->state_loaded();
}

// The hot loop.  For every bar of one slab, in stored order: current length from the updated
// coordinates, engineering strain, the bar law (which updates ε_max), and the force along the
// current bar direction scattered to both ends.  No allocation, no virtual call.
template <bool kEnergy, bool kCommit, class Law>
void LatticeBarForces::bar_forces(const Law& law) {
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
  // The slabs [slab_lo, slab_end) of this rank (all of them on one process).
  const std::size_t slab_lo = slab_lo_, slab_end = std::min(slab_end_, slabs);
  const std::size_t* begin = bars.slab_begin.data();
  const std::size_t n = fx_.size();
  // The nodes whose forces are zeroed first (all of them on one process).
  const std::size_t zero_lo = std::min(zero_lo_, n), zero_end = std::min(zero_end_, n);

  // One bar at its current length: the law (which advances its history), the work done on it
  // over the last step (trapezoidal, like the integrator's own balance), the committed history
  // and break time, and its energies.  Returns the axial force.  Both bar loops below use it.
  struct Sums {
    double stored = 0.0, dissipated = 0.0, work = 0.0;
  };
  // (p: the bar's parameters, BarRuns::Class, from its class or from the columns.)
  const auto bar_update = [=](std::size_t b, const BarRuns::Class& p, double length, Sums& sums) {
    const double strain = length * p.inverse_rest_length - 1.0;
    const auto bar = law.at(p.stiffness, p.peak_strain, p.ultimate_strain);
    BarHistory history{emax[b], 0.0};
    if constexpr (kMinStrain) history.min_strain = emin[b];
    const double force = bar.force(strain, history);
    sums.work += 0.5 * (f_prev[b] + force) * (length - l_prev[b]);
    if constexpr (kCommit) {
      // The step at which a bar breaks, stamped here (rarely taken, so well predicted).
      if (history.max_strain >= p.ultimate_strain && emax[b] < p.ultimate_strain) {
        break_time[b] = now;
      }
      emax[b] = history.max_strain;
      if constexpr (kMinStrain) emin[b] = history.min_strain;
      f_prev[b] = force;
      l_prev[b] = length;
    }
    if constexpr (kEnergy) {
      sums.stored += bar.stored_energy(strain, history, p.rest_length);
      sums.dissipated += bar.dissipated_energy(history, p.rest_length);
    }
    return force;
  };
  const auto columns = [=](std::size_t b) {
    return BarRuns::Class{inv_l0[b], ea[b], ep[b], er[b], l0[b]};
  };
  // One bar between nodes a and c: its force scattered to both ends.
  const auto bar_between = [=](std::size_t b, const BarRuns::Class& p, std::uint32_t a,
                               std::uint32_t c, Sums& sums) {
    const double dx = x[c] - x[a], dy = y[c] - y[a], dz = z[c] - z[a];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double scale = bar_update(b, p, length, sums) / length;
    fx[a] += scale * dx;
    fy[a] += scale * dy;
    fz[a] += scale * dz;
    fx[c] -= scale * dx;
    fy[c] -= scale * dy;
    fz[c] -= scale * dz;
  };
  const bool implicit = !runs_.empty();
  // r node-index steps of `step` (modulo 2³², as the run table checked them).
  const auto stride = [](std::int32_t step, std::uint32_t r) {
    return static_cast<std::uint32_t>(step) * r;
  };
  const BarRuns::Class* classes = runs_.classes.data();
  const std::uint16_t* class_of = runs_.class_of.data();
  const BarRuns::Slot* slots = runs_.slots.data();
  const std::uint16_t* slot_class = runs_.slot_class.data();
  const BarRuns::Run* runs = runs_.runs.data();
  const std::size_t* slab_runs = runs_.slab_runs.data();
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
    for (std::size_t i = zero_lo; i < zero_end; ++i) {
      fx[i] = 0.0;
      fy[i] = 0.0;
      fz[i] = 0.0;
    }
    // implicit_lanes: the lanes take the elastic bars of a committed step without energies, for a
    // law without compressive history (bar_lanes.hpp); the rest goes through bar_update.
    const bool lanes_on = implicit && lanes_ && kCommit && !kEnergy && !kMinStrain;
    const int lane_count = bar_lane_count();
    BarLaneBlock block;
    block.x = x;
    block.y = y;
    block.z = z;
    block.classes = classes;
    block.class_of = class_of;
    for (std::size_t colour = 0; colour < 2; ++colour) {
      const std::size_t first = slab_lo + ((slab_lo & 1U) != colour ? 1 : 0);
      // Slabs of one colour share no node: no two threads write the same node.
#pragma omp for schedule(dynamic, 1)
      for (std::size_t s = first; s < slab_end; s += 2) {
        Sums sums;
        if (implicit) {
          // The slab's runs in order: repetition by repetition, slot by slot, which is the
          // stored order (bar_runs.hpp).
          for (std::size_t k = slab_runs[s]; k < slab_runs[s + 1]; ++k) {
            const BarRuns::Run& run = runs[k];
            const BarRuns::Slot* motif = slots + run.first_slot;
            std::size_t b = run.first_bar;
            std::uint32_t r = 0;
            if (lanes_on && run.period <= kLaneSlots &&
                run.repeats >= static_cast<std::uint32_t>(lane_count)) {
              // Blocks of lane_count repetitions: geometry and elastic law in lanes, then the
              // scatter and the sums bar by bar in stored order (bar_lanes.hpp).
              for (std::uint32_t q = 0; q < run.period; ++q) {
                const std::uint16_t c = slot_class[run.first_slot + q];
                block.slot_class[q] = c == BarRuns::kMixedClasses ? nullptr : classes + c;
              }
              block.motif = motif;
              block.period = run.period;
              for (; r + lane_count <= run.repeats; r += lane_count) {
                block.first_bar = b;
                block.repetition = r;
                bar_lane_block(block);
                for (int l = 0; l < lane_count; ++l) {
                  for (std::uint32_t q = 0; q < run.period; ++q, ++b) {
                    const std::uint32_t rep = r + static_cast<std::uint32_t>(l);
                    const std::uint32_t a = motif[q].a + stride(motif[q].stride_a, rep);
                    const std::uint32_t c = motif[q].b + stride(motif[q].stride_b, rep);
                    const BarRuns::Class& p = classes[class_of[b]];
                    // ε_max' as the law takes it (std::max), and the elastic test of
                    // bar_lanes.hpp.
                    const double max_strain = std::max(emax[b], block.strain[q][l]);
                    if (!(max_strain <= p.peak_strain && max_strain < p.ultimate_strain)) {
                      bar_between(b, p, a, c, sums);
                      continue;
                    }
                    const double force = block.force[q][l], length = block.length[q][l];
                    sums.work += 0.5 * (f_prev[b] + force) * (length - l_prev[b]);
                    emax[b] = max_strain;
                    f_prev[b] = force;
                    l_prev[b] = length;
                    fx[a] += block.fx[q][l];
                    fy[a] += block.fy[q][l];
                    fz[a] += block.fz[q][l];
                    fx[c] -= block.fx[q][l];
                    fy[c] -= block.fy[q][l];
                    fz[c] -= block.fz[q][l];
                  }
                }
              }
            }
            for (; r < run.repeats; ++r) {
              for (std::uint32_t q = 0; q < run.period; ++q, ++b) {
                bar_between(b, classes[class_of[b]], motif[q].a + stride(motif[q].stride_a, r),
                            motif[q].b + stride(motif[q].stride_b, r), sums);
              }
            }
          }
        } else {
          for (std::size_t b = begin[s]; b < begin[s + 1]; ++b) {
            bar_between(b, columns(b), na[b], nb[b], sums);
          }
        }
        close_group(s, sums);
      }
    }
    // Mirror bars (few: one per module face on a symmetry plane), after both colours, serially
    // and in stored order.  Length = distance of the node to its plane; the force acts along the
    // plane normal (see network.hpp).  A distributed run computes this rank's list of them, in
    // the same order, and adds the forces of its own nodes only (decomposition.hpp).
#pragma omp single
    {
      const std::size_t first = net_.first_mirror_bar(), last = bars.size();
      const double* comps[3] = {x, y, z};
      double* forces[3] = {fx, fy, fz};
      const std::size_t own_lo = own_lo_, own_end = own_end_;
      Sums sums;
      const auto mirror_bar = [&](std::size_t b) {
        const std::uint32_t a = na[b];
        const int axis = net_.mirror_axis[b - first];
        const double offset = comps[axis][a] - net_.mirror_plane[b - first];
        const double force = bar_update(b, columns(b), std::abs(offset), sums);
        // Tension pulls toward the plane.
        if (a >= own_lo && a < own_end) forces[axis][a] -= offset >= 0.0 ? force : -force;
      };
      if (mirror_bars_ == nullptr) {
        for (std::size_t b = first; b < last; ++b) mirror_bar(b);
      } else {
        for (std::uint32_t b : *mirror_bars_) mirror_bar(b);
      }
      close_group(slabs, sums);
    }
  }
}

void LatticeBarForces::evaluate(bool energy, bool commit) {
  // The network's law, chosen here once per evaluation: bar_forces is compiled for its kernel.
  visit_bar_law(net_.bars.law_settings, [&](const auto& law) {
    if (commit) {
      if (energy) {
        bar_forces<true, true>(law);
      } else {
        bar_forces<false, true>(law);
      }
    } else {
      bar_forces<true, false>(law);
    }
  });
}

void LatticeBarForces::share_slab_energies(const Decomposition& part, Communicator& comm) {
  // Each slab's three partials from the rank that owns it, copied, then summed by add_to in
  // slab order on every rank, as on one process.  The counts are the plan's: set once.
  if (slab_counts_.size() != part.owned_slabs.size()) {
    slab_counts_.assign(part.owned_slabs.size(), 0);
    slab_displs_.assign(part.owned_slabs.size(), 0);
    int total = 0;
    for (std::size_t r = 0; r < slab_counts_.size(); ++r) {
      slab_counts_[r] = 3 * static_cast<int>(part.owned_slabs[r].size());
      slab_displs_[r] = total;
      total += slab_counts_[r];
    }
    slab_buffer_.assign(static_cast<std::size_t>(total), 0.0);
  }
  const std::vector<int>&counts = slab_counts_, &displs = slab_displs_;
  const std::size_t me = static_cast<std::size_t>(comm.rank());
  double* out = slab_buffer_.data() + displs[me];
  for (std::uint32_t s : part.owned_slabs[me]) {
    *out++ = slabs_.stored[s];
    *out++ = slabs_.dissipated[s];
    *out++ = slabs_.work_now[s];
  }
  comm.allgatherv(slab_buffer_.data(), counts, displs);
  const double* in = slab_buffer_.data();
  for (const auto& owned : part.owned_slabs) {
    for (std::uint32_t s : owned) {
      slabs_.stored[s] = *in++;
      slabs_.dissipated[s] = *in++;
      slabs_.work_now[s] = *in++;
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
  // This rank's blocks [b0, b0 + blocks) (every block on one process), shared among its threads.
  const std::size_t r = static_cast<std::size_t>(rank_);
  const std::size_t b0 = part_ ? part_->block_begin[r] : 0;
  const std::size_t blocks = part_ ? part_->block_begin[r + 1] - b0 : block_kinetic_.size();
  const std::size_t parts = static_cast<std::size_t>(threads_);
  std::vector<std::size_t> thread_of(blocks);
  for (std::size_t blk = 0; blk < blocks; ++blk) thread_of[blk] = blk * parts / blocks;
  if (!part_) {
    const std::vector<std::size_t> asked = model_->node_block_threads(blocks, kBlock, threads_);
    if (!asked.empty()) thread_of = asked;
  }
  node_block_begin_.assign(parts + 1, 0);
  for (std::size_t blk = 0; blk < blocks; ++blk) ++node_block_begin_[thread_of[blk] + 1];
  for (std::size_t u = 0; u < parts; ++u) node_block_begin_[u + 1] += node_block_begin_[u];
  node_blocks_.resize(blocks);
  std::vector<std::size_t> next(node_block_begin_.begin(), node_block_begin_.end() - 1);
  for (std::size_t blk = 0; blk < blocks; ++blk) node_blocks_[next[thread_of[blk]]++] = b0 + blk;
}

Decomposition Simulation::plan_decomposition(int ranks) const {
  std::vector<std::uint32_t> gauges;
  for (const auto& m : motions_) gauges.insert(gauges.end(), m.nodes.begin(), m.nodes.end());
  for (const auto& f : forces_) gauges.insert(gauges.end(), f.nodes.begin(), f.nodes.end());
  for (const auto& p : probes_) gauges.insert(gauges.end(), p.nodes.begin(), p.nodes.end());
  return Decomposition::plan(net_, kBlock, ranks, std::move(gauges));
}

void Simulation::distribute(Communicator& comm) {
  if (comm.size() == 1) return;  // the single-process path, unchanged
  if (lattice_ == nullptr || rotations_ != nullptr || model_->follows_nodes()) {
    throw std::invalid_argument(
        "the particle front end is not supported under MPI yet: run this case on one process");
  }
  if (state_.step != 0) throw std::logic_error("Simulation::distribute after the first step");
  part_ = std::make_unique<Decomposition>(plan_decomposition(comm.size()));
  comm_ = &comm;
  rank_ = comm.rank();
  const std::size_t r = static_cast<std::size_t>(rank_);
  static_cast<LatticeBarForces*>(lattice_)->compute_slabs(
      part_->slab_lo[r], part_->slab_end[r], part_->node_begin[r], part_->node_begin[r + 1],
      part_->mirror_bars[r]);
  node_block_begin_.clear();  // reassigned to this rank's blocks at the next step
  halo_to_.clear();
  halo_from_.clear();
  halo_send_.clear();
  halo_receive_.clear();
  for (const auto& l : part_->send[r]) {
    halo_to_.push_back(l.peer);
    halo_send_.emplace_back(3 * l.nodes.size());
  }
  for (const auto& l : part_->receive[r]) {
    halo_from_.push_back(l.peer);
    halo_receive_.emplace_back(3 * l.nodes.size());
  }
  const std::size_t ranks = static_cast<std::size_t>(part_->ranks);
  gauge_counts_.assign(ranks, 0);
  gauge_displs_.assign(ranks, 0);
  block_counts_.assign(ranks, 0);
  block_displs_.assign(ranks, 0);
  for (std::size_t q = 0; q < ranks; ++q) {
    gauge_displs_[q] = 3 * static_cast<int>(part_->gauge_begin[q]);
    gauge_counts_[q] = 3 * static_cast<int>(part_->gauge_begin[q + 1] - part_->gauge_begin[q]);
    block_displs_[q] = 4 * static_cast<int>(part_->block_begin[q]);
    block_counts_[q] = 4 * static_cast<int>(part_->block_begin[q + 1] - part_->block_begin[q]);
  }
  gauge_buffer_.assign(3 * part_->gauge_nodes.size(), 0.0);
  block_buffer_.assign(4 * part_->blocks, 0.0);
}

void Simulation::exchange_halo() {
  const ScopedSeconds timer(exchange_seconds_);
  // The positions of the halo nodes from their owners: every bar this rank computes then sees
  // the positions the single process sees.
  const std::size_t r = static_cast<std::size_t>(rank_);
  for (std::size_t k = 0; k < halo_send_.size(); ++k) {
    double* out = halo_send_[k].data();
    for (std::uint32_t i : part_->send[r][k].nodes) {
      *out++ = state_.x[i];
      *out++ = state_.y[i];
      *out++ = state_.z[i];
    }
  }
  comm_->exchange(halo_to_, halo_send_, halo_from_, halo_receive_);
  for (std::size_t k = 0; k < halo_receive_.size(); ++k) {
    const double* in = halo_receive_[k].data();
    for (std::uint32_t i : part_->receive[r][k].nodes) {
      state_.x[i] = *in++;
      state_.y[i] = *in++;
      state_.z[i] = *in++;
    }
  }
}

void Simulation::share_gauge_forces() {
  const ScopedSeconds timer(exchange_seconds_);
  // The bar force of every gauge node from its owner (the only rank that has all its bars).
  const std::size_t r = static_cast<std::size_t>(rank_);
  const std::vector<std::uint32_t>& g = part_->gauge_nodes;
  for (std::size_t k = part_->gauge_begin[r]; k < part_->gauge_begin[r + 1]; ++k) {
    gauge_buffer_[3 * k] = fx_[g[k]];
    gauge_buffer_[3 * k + 1] = fy_[g[k]];
    gauge_buffer_[3 * k + 2] = fz_[g[k]];
  }
  comm_->allgatherv(gauge_buffer_.data(), gauge_counts_, gauge_displs_);
  for (std::size_t k = 0; k < g.size(); ++k) {
    fx_[g[k]] = gauge_buffer_[3 * k];
    fy_[g[k]] = gauge_buffer_[3 * k + 1];
    fz_[g[k]] = gauge_buffer_[3 * k + 2];
  }
}

void Simulation::share_block_sums() {
  const ScopedSeconds timer(exchange_seconds_);
  // The node blocks' ledger partials (and finiteness) as values, summed in block order after.
  const std::size_t r = static_cast<std::size_t>(rank_);
  for (std::size_t blk = part_->block_begin[r]; blk < part_->block_begin[r + 1]; ++blk) {
    block_buffer_[4 * blk] = block_old2_[blk];
    block_buffer_[4 * blk + 1] = block_kinetic_[blk];
    block_buffer_[4 * blk + 2] = block_new2_[blk];
    block_buffer_[4 * blk + 3] = block_bad_[blk] != 0 ? 1.0 : 0.0;
  }
  comm_->allgatherv(block_buffer_.data(), block_counts_, block_displs_);
  for (std::size_t blk = 0; blk < part_->blocks; ++blk) {
    block_old2_[blk] = block_buffer_[4 * blk];
    block_kinetic_[blk] = block_buffer_[4 * blk + 1];
    block_new2_[blk] = block_buffer_[4 * blk + 2];
    block_bad_[blk] = block_buffer_[4 * blk + 3] != 0.0 ? 1 : 0;
  }
}

void Simulation::gather_state() {
  if (!part_) return;
  const ScopedSeconds timer(gather_seconds_);
  // Rank r's owned nodes (6 columns), the bars of its owned slabs (4 or 5 columns) and those
  // slabs' work so far (a checkpoint of rank 0's state continues the ledger).
  const bool crushable = !state_.min_strain.empty();
  const std::size_t bar_columns = crushable ? 5 : 4;
  const std::size_t ranks = static_cast<std::size_t>(part_->ranks);
  std::vector<int> counts(ranks), displs(ranks);
  int total = 0;
  for (std::size_t q = 0; q < ranks; ++q) {
    counts[q] = static_cast<int>(6 * (part_->node_begin[q + 1] - part_->node_begin[q]) +
                                 bar_columns * part_->owned_bars[q] + part_->owned_slabs[q].size());
    displs[q] = total;
    total += counts[q];
  }
  double* node_cols[6] = {state_.x.data(),  state_.y.data(),  state_.z.data(),
                          state_.vx.data(), state_.vy.data(), state_.vz.data()};
  double* bar_cols[5] = {state_.max_strain.data(), state_.break_time.data(),
                         state_.bar_force.data(), state_.bar_length.data(),
                         crushable ? state_.min_strain.data() : nullptr};
  const auto walk = [&](std::size_t q, double* buffer, bool pack) {
    double* p = buffer;
    for (double* col : node_cols) {
      for (std::size_t i = part_->node_begin[q]; i < part_->node_begin[q + 1]; ++i, ++p) {
        if (pack) {
          *p = col[i];
        } else {
          col[i] = *p;
        }
      }
    }
    for (std::uint32_t s : part_->owned_slabs[q]) {
      const auto [b0, b1] = Decomposition::group_bars(net_, s);
      for (std::size_t c = 0; c < bar_columns; ++c) {
        double* col = bar_cols[c];
        for (std::size_t b = b0; b < b1; ++b, ++p) {
          if (pack) {
            *p = col[b];
          } else {
            col[b] = *p;
          }
        }
      }
    }
    for (std::uint32_t s : part_->owned_slabs[q]) {
      if (pack) {
        *p++ = state_.slab_work[s];
      } else {
        state_.slab_work[s] = *p++;
      }
    }
  };
  const std::size_t me = static_cast<std::size_t>(rank_);
  gather_mine_.resize(static_cast<std::size_t>(counts[me]));  // (the same size at every snapshot)
  walk(me, gather_mine_.data(), true);
  gather_all_.resize(rank_ == 0 ? static_cast<std::size_t>(total) : 0);
  comm_->gatherv_to_root(gather_mine_.data(), counts[me], gather_all_.data(), counts, displs);
  if (rank_ != 0) return;
  for (std::size_t q = 1; q < ranks; ++q) {
    walk(q, gather_all_.data() + displs[q], false);
  }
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
  if (!model_->prepare(blowup_)) return false;
  if (part_) exchange_halo();
  model_->evaluate(record || !commit, commit);
  if (part_) {
    share_gauge_forces();
    if (record || !commit) {
      const ScopedSeconds timer(exchange_seconds_);
      static_cast<LatticeBarForces*>(lattice_)->share_slab_energies(*part_, *comm_);
    }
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
  // The gauge nodes of other ranks: advanced here too, from the same values (decomposition.hpp).
  const auto for_foreign_gauges = [&](const auto& f) {
    const std::size_t r = static_cast<std::size_t>(rank_);
    const std::vector<std::uint32_t>& g = part_->gauge_nodes;
    for (std::size_t q = 0; q < g.size(); ++q) {
      if (q == part_->gauge_begin[r]) q = part_->gauge_begin[r + 1];
      if (q < g.size()) f(g[q]);
    }
  };
  if (part_ && !velocity_in_node_loop)
    for_foreign_gauges([&](std::size_t i) { free_velocity(i, i + 1); });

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
  model_->add_boundary_work(work);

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
    model_->read_gauges(reading_);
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
  const bool rotating = rotations_ != nullptr;
  const bool follows = model_->follows_nodes();
  ForceModel& model = *model_;
  // The rotations, block by block with the translations (no parallel region of their own).
  RotationStep rotation{};
  if (rotating) {
    rotation = {state_.wx.data(),
                state_.wy.data(),
                state_.wz.data(),
                mx_.data(),
                my_.data(),
                mz_.data(),
                inv_inertia_.data(),
                rotations_->inertia->data(),
                wnx_.data(),
                wny_.data(),
                wnz_.data(),
                state_.qw.data(),
                state_.qx.data(),
                state_.qy.data(),
                state_.qz.data(),
                dt,
                keep,
                inv_gain,
                rotations_->planar,
                commit};
  }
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
    if (rotating) {
      const std::array<double, 3> sums = advance_rotations(rotation, lo, hi);
      block_rot_old2_[blk] = sums[0];
      block_rot_cross_[blk] = sums[1];
      block_rot_new2_[blk] = sums[2];
    }
    if (follows) model.node_block_moved(blk, lo, hi, commit);
  });
  if (part_) {
    for_foreign_gauges([&](std::size_t i) {
      if (velocity_in_node_loop) free_velocity(i, i + 1);
      if (commit) {
        px[i] += dt * nx[i];
        py[i] += dt * ny[i];
        pz[i] += dt * nz[i];
      }
    });
    share_block_sums();
  }
  if (rotating) {
    double rot_old2 = 0.0, rot_cross = 0.0, rot_new2 = 0.0;
    for (std::size_t blk = 0; blk < blocks; ++blk) {
      rot_old2 += block_rot_old2_[blk];
      rot_cross += block_rot_cross_[blk];
      rot_new2 += block_rot_new2_[blk];
    }
    rot_old2_ = rot_old2;
    rot_cross_ = rot_cross;
    rot_new2_ = rot_new2;
  }
  if (follows) model.nodes_moved(commit);
  double old2 = 0.0, cross = 0.0, new2 = 0.0;
  bool bad = false;
  for (std::size_t blk = 0; blk < blocks; ++blk) {
    old2 += block_old2_[blk];
    cross += block_kinetic_[blk];
    new2 += block_new2_[blk];
    bad = bad || block_bad_[blk] != 0;
  }
  if (rotating && !std::isfinite(rot_new2_)) bad = true;
  if (bad) {
    std::size_t first = 0;
    while (first < n && std::isfinite(vnx_[first] + vny_[first] + vnz_[first])) ++first;
    if (first == n) first = 0;  // a non-finite spin: named by the node loop below
    if (rotating) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(wnx_[i] + wny_[i] + wnz_[i] + vnx_[i] + vny_[i] + vnz_[i])) {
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
  if (rotating) {
    integ.rotational_damping +=
        booked * 0.5 * c * dt * (integ.rotational_damping_power + 0.5 * (rot_old2_ + rot_cross_));
    integ.rotational_damping_power = 0.5 * (rot_cross_ + rot_new2_);
    integ.friction += model.dissipated_in_step();
  }
  integ.max_external_work = std::max(integ.max_external_work, std::abs(integ.external_work));

  if (record) {
    ledger_.time = t;
    ledger_.external_work = integ.external_work;
    ledger_.kinetic = 0.5 * cross;
    // Elastic energy and fracture dissipation (work done on the bars minus what they store; the
    // law's own dissipated_energy(ε_max) is the same to O(Δt²) and is reported beside it), and
    // the model's own terms.
    model.add_energies(ledger_);
    ledger_.fracture_law -= initial_law_dissipation_;
    ledger_.damping = integ.damping;
    ledger_.max_external_work = integ.max_external_work;
    if (rotating) {
      ledger_.rotational_kinetic = 0.5 * rot_cross_;
      ledger_.rotational_damping = integ.rotational_damping;
      ledger_.friction = integ.friction;
    }
  }
  if (!commit) return true;

  state_.integrals = integ;
  state_.boundary_force.swap(boundary_force_now_);
  state_.vx.swap(vnx_);
  state_.vy.swap(vny_);
  state_.vz.swap(vnz_);
  if (rotating) {
    state_.wx.swap(wnx_);
    state_.wy.swap(wny_);
    state_.wz.swap(wnz_);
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
