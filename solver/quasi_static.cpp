#include "quasi_static.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <cholmod.h>

#include "bar_history.hpp"
#include "cholmod_llt.hpp"
#include "stiffness.hpp"

namespace ldem {

using SpMat = Eigen::SparseMatrix<double>;

struct QuasiStaticSolver::Impl {
  std::size_t nodes = 0, dofs = 0, bars = 0;
  std::size_t first_mirror = 0;
  std::vector<int> free_index;    // DOF → position among the free DOFs, −1 if prescribed
  std::vector<double> pattern_u;  // p_d on prescribed DOFs (0 on free ones)
  std::vector<double> pattern_f;  // applied force pattern per DOF
  std::vector<char> loaded;       // DOFs whose external force or motion can do work
  // Per bar: reference unit vector, EA/L0, the DOFs of its ends (mirror bars: one DOF, sign).
  std::vector<double> nx, ny, nz, k0;
  std::vector<double> mirror_sign;
  // Numeric assembly of the lower triangle of K_FF: for bar b the entries
  // [entry_begin[b], entry_begin[b+1]) add k0_b·s_b·coef to values[slot].
  std::vector<std::size_t> entry_begin;
  std::vector<int> slot;
  std::vector<double> coef;
  // −K_FP·p into the right-hand side: rhs[row] −= k0_b·s_b·value.
  std::vector<std::size_t> rhs_begin;
  std::vector<int> rhs_row;
  std::vector<double> rhs_value;
  SpMat kff;
  // CHOLMOD's simplicial LDLᵀ of K_FF, kept equal to the current secant ratios by rank-k
  // updates/downdates (cholmod_updown) for the few bars whose secant changes between solves, in an
  // iteration and from one increment to the next, and refactorised only where many bars changed
  // or every kModificationsPerRefactorisation rounds (bring_factor in solve_to).  On the loop's 28
  // x 8 beam a refactorisation costs ~6 ms, the updates of an iteration ~1 ms.
  cholmod_common cc;
  cholmod_factor* factor_L = nullptr;
  std::vector<int> inverse_perm;  // free DOF → row of the permuted factor
  CheckedLLT check;
  std::vector<std::size_t> changed;  // scratch: bars whose secant ratio changed
  std::vector<double> old_factor;
  bool factorised = false;  // a numeric factorisation exists
  int modifications = 0;    // rounds of updates/downdates since the last refactorisation
  // Anderson acceleration of the secant iteration (see solve_to): the iterate is the softening
  // excess h = max(0, ε_max − ε_p)/ε_p of every bar, with the last kAndersonDepth differences.
  // df/dg hold kAndersonDepth columns, allocated once; `anderson_count` are in use, the oldest
  // at `anderson_oldest` (a ring, so an iteration allocates nothing).
  std::vector<double> h_in, h_out, f_prev, g_mix_prev;
  std::vector<std::vector<double>> df, dg;
  std::size_t anderson_count = 0, anderson_oldest = 0;
  // Iteration state.
  std::vector<double> factor;  // secant ratio of each bar in the current solve
  // Event steps (settings.event_bars > 0): the committed secant ratios and strains, the control
  // they belong to, and the scratch of the bars' predicted fractions of the step to their peaks.
  std::vector<double> committed_factor, committed_strain, event_fraction;
  std::vector<double> strain_rate;  // d strain / d control over the last committed sub-step
  bool have_rate = false;
  double committed_control = 0.0;
  std::vector<double> trial_history;
  std::vector<double> trial_min_history;  // compressive failure only: trial ε_min of each bar
  std::vector<double> strain;
  Eigen::VectorXd u1, rhs;
  std::vector<double> u, fint;  // all DOFs
  double lambda = 0.0;
  // Committed state for the work integral.
  std::vector<double> u_prev, g_prev;
};

namespace {

// Anderson mixing depth (Walker & Ni 2011, SIAM J. Numer. Anal. 49:1715, "Anderson acceleration
// for fixed-point iterations", Type II).  The secant iteration converges linearly, with a
// contraction near 0.95 per iteration where the crack grows (measured on cases/06), so most of
// the cost sits in a few hundred iterations of a geometric tail; mixing the last 3 iterates
// removes most of it.
constexpr int kAndersonDepth = 3;

// Refactorise after this many rounds of updates/downdates (across steps), which bounds the
// round-off that repeated modifications of the factor accumulate.
constexpr int kModificationsPerRefactorisation = 25;

int dof_of(std::uint32_t node, int component) {
  return 3 * static_cast<int>(node) + component;
}

// CHOLMOD view of the lower triangle stored in an Eigen column-major compressed matrix.
cholmod_sparse view(SpMat& k) {
  cholmod_sparse a{};
  a.nrow = static_cast<std::size_t>(k.rows());
  a.ncol = static_cast<std::size_t>(k.cols());
  a.nzmax = static_cast<std::size_t>(k.nonZeros());
  a.p = k.outerIndexPtr();
  a.i = k.innerIndexPtr();
  a.x = k.valuePtr();
  a.stype = -1;  // symmetric, lower triangle stored
  a.itype = CHOLMOD_INT;
  a.xtype = CHOLMOD_REAL;
  a.dtype = CHOLMOD_DOUBLE;
  a.sorted = 1;
  a.packed = 1;
  return a;
}

}  // namespace

QuasiStaticSolver::QuasiStaticSolver(const Network& net, QuasiStaticSettings settings,
                                     std::vector<PrescribedMotion> motions,
                                     std::vector<AppliedForce> forces, std::vector<Probe> probes)
    : net_(net),
      settings_(std::move(settings)),
      motions_(std::move(motions)),
      forces_(std::move(forces)),
      probes_(std::move(probes)),
      impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const Bars& bars = net.bars;
  const Nodes& X = net.nodes;
  m.nodes = X.size();
  m.dofs = 3 * m.nodes;
  m.bars = bars.size();
  m.first_mirror = net.first_mirror_bar();
  if (settings_.steps < 1) throw std::invalid_argument("quasi_static.steps must be >= 1");
  if (!(settings_.final_control != 0.0) || !std::isfinite(settings_.final_control)) {
    throw std::invalid_argument("quasi_static.final_control must be a nonzero finite length");
  }
  if (settings_.control_nodes.empty()) {
    throw std::invalid_argument("quasi_static.control_nodes selects no node");
  }

  // Prescribed DOFs and the loading pattern.
  std::vector<char> prescribed(m.dofs, 0);
  m.pattern_u.assign(m.dofs, 0.0);
  m.pattern_f.assign(m.dofs, 0.0);
  m.loaded.assign(m.dofs, 0);
  for (int c = 0; c < 3; ++c) {
    if (!settings_.fixed_component[c]) continue;
    for (std::size_t i = 0; i < m.nodes; ++i) prescribed[3 * i + c] = 1;
  }
  bool any_pattern = false;
  for (const PrescribedMotion& pm : motions_) {
    if (pm.nodes.empty()) {
      throw std::invalid_argument("boundary " + pm.name + " selects no node");
    }
    if (pm.kind == PrescribedMotion::Kind::velocity && pm.value != 0.0) {
      throw std::invalid_argument(
          "boundary " + pm.name +
          " prescribes a velocity: the quasi-static solver scales displacements, write "
          "displacement = u [m] (its value sets the loading pattern)");
    }
    const double p = pm.kind == PrescribedMotion::Kind::displacement ? pm.value : 0.0;
    for (std::uint32_t n : pm.nodes) {
      const int d = dof_of(n, pm.component);
      if (prescribed[d] && m.pattern_u[d] != p) {
        throw std::invalid_argument("boundary " + pm.name + " prescribes node " +
                                    std::to_string(n) +
                                    " a displacement another boundary already prescribes");
      }
      prescribed[d] = 1;
      m.pattern_u[d] = p;
      m.loaded[d] = 1;
      any_pattern = any_pattern || p != 0.0;
    }
  }
  for (const AppliedForce& af : forces_) {
    if (af.nodes.empty()) throw std::invalid_argument("force " + af.name + " selects no node");
    const double share = af.total / static_cast<double>(af.nodes.size());
    for (std::uint32_t n : af.nodes) {
      m.pattern_f[dof_of(n, af.component)] += share;
      m.loaded[dof_of(n, af.component)] = 1;
    }
    any_pattern = any_pattern || af.total != 0.0;
  }
  if (!any_pattern) {
    throw std::invalid_argument(
        "the quasi-static loading pattern is empty: give a boundary a nonzero displacement or a "
        "force a nonzero total");
  }
  m.free_index.assign(m.dofs, -1);
  int free_count = 0;
  for (std::size_t d = 0; d < m.dofs; ++d) {
    if (!prescribed[d]) m.free_index[d] = free_count++;
  }
  for (std::uint32_t n : settings_.control_nodes) {
    if (prescribed[dof_of(n, settings_.control_component)] &&
        m.pattern_u[dof_of(n, settings_.control_component)] == 0.0) {
      // A fixed control DOF is allowed only in the reference set.
      throw std::invalid_argument("quasi_static.control_nodes includes node " + std::to_string(n) +
                                  " whose controlled component is fixed");
    }
  }

  // Bar geometry on the reference configuration.
  m.nx.resize(m.bars);
  m.ny.resize(m.bars);
  m.nz.resize(m.bars);
  m.k0.resize(m.bars);
  m.mirror_sign.assign(m.bars, 0.0);
  for (std::size_t b = 0; b < m.bars; ++b) {
    m.k0[b] = bars.stiffness[b] * bars.inverse_rest_length[b];
    const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
    if (b >= m.first_mirror && bars.kind[b] == BarKind::mirror) {
      const int axis = net.mirror_axis[b - m.first_mirror];
      const double pos = axis == 0 ? X.x[a] : axis == 1 ? X.y[a] : X.z[a];
      m.mirror_sign[b] = pos >= net.mirror_plane[b - m.first_mirror] ? 1.0 : -1.0;
      continue;
    }
    const double dx = X.x[c] - X.x[a], dy = X.y[c] - X.y[a], dz = X.z[c] - X.z[a];
    const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
    m.nx[b] = dx / len;
    m.ny[b] = dy / len;
    m.nz[b] = dz / len;
  }

  // Sparsity pattern of the lower triangle of K_FF.
  auto bar_dofs = [&](std::size_t b, int(&d)[6], double(&n)[3], int& count) {
    const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
    if (m.mirror_sign[b] != 0.0) {
      d[0] = dof_of(a, net.mirror_axis[b - m.first_mirror]);
      count = 1;
      return;
    }
    n[0] = m.nx[b];
    n[1] = m.ny[b];
    n[2] = m.nz[b];
    for (int k = 0; k < 3; ++k) {
      d[k] = dof_of(a, k);
      d[3 + k] = dof_of(c, k);
    }
    count = 6;
  };
  // K_bar[i][j] = k·σ_i σ_j n_{i%3} n_{j%3} with σ = +1 for node A's DOFs, −1 for B's.
  auto entry = [&](int count, const double(&n)[3], int i, int j) {
    if (count == 1) return 1.0;
    const double si = i < 3 ? 1.0 : -1.0, sj = j < 3 ? 1.0 : -1.0;
    return si * sj * n[i % 3] * n[j % 3];
  };
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(21 * m.bars + m.dofs);
  for (std::size_t d = 0; d < m.dofs; ++d) {
    if (m.free_index[d] >= 0) triplets.emplace_back(m.free_index[d], m.free_index[d], 0.0);
  }
  for (std::size_t b = 0; b < m.bars; ++b) {
    int d[6];
    double n[3] = {0, 0, 0};
    int count = 0;
    bar_dofs(b, d, n, count);
    for (int i = 0; i < count; ++i) {
      const int fi = m.free_index[d[i]];
      if (fi < 0) continue;
      for (int j = 0; j < count; ++j) {
        const int fj = m.free_index[d[j]];
        if (fj >= 0 && fi >= fj) triplets.emplace_back(fi, fj, 1.0);
      }
    }
  }
  m.kff.resize(free_count, free_count);
  m.kff.setFromTriplets(triplets.begin(), triplets.end());
  m.kff.makeCompressed();
  triplets.clear();
  triplets.shrink_to_fit();
  const int* outer = m.kff.outerIndexPtr();
  const int* inner = m.kff.innerIndexPtr();
  auto slot_of = [&](int row, int col) {
    const int* first = inner + outer[col];
    const int* last = inner + outer[col + 1];
    const int* it = std::lower_bound(first, last, row);
    return static_cast<int>(it - inner);
  };
  m.entry_begin.assign(m.bars + 1, 0);
  m.rhs_begin.assign(m.bars + 1, 0);
  for (std::size_t b = 0; b < m.bars; ++b) {
    int d[6];
    double n[3] = {0, 0, 0};
    int count = 0;
    bar_dofs(b, d, n, count);
    for (int i = 0; i < count; ++i) {
      const int fi = m.free_index[d[i]];
      if (fi < 0) continue;
      for (int j = 0; j < count; ++j) {
        const int fj = m.free_index[d[j]];
        const double e = entry(count, n, i, j);
        if (fj >= 0) {
          if (fi >= fj && e != 0.0) {
            m.slot.push_back(slot_of(fi, fj));
            m.coef.push_back(e);
          }
        } else if (m.pattern_u[d[j]] != 0.0 && e != 0.0) {
          m.rhs_row.push_back(fi);
          m.rhs_value.push_back(e * m.pattern_u[d[j]]);
        }
      }
    }
    m.entry_begin[b + 1] = m.slot.size();
    m.rhs_begin[b + 1] = m.rhs_row.size();
  }

  // Start: intact (or notched) bars, zero displacement.
  state_.x = X.x;
  state_.y = X.y;
  state_.z = X.z;
  state_.vx.assign(m.nodes, 0.0);
  state_.vy.assign(m.nodes, 0.0);
  state_.vz.assign(m.nodes, 0.0);
  state_.max_strain = net.initial_max_strain;
  state_.max_strain.resize(m.bars, 0.0);
  state_.bar_force.assign(m.bars, 0.0);
  state_.bar_length = bars.rest_length;
  state_.slab_work.assign(bars.slab_count() + 1, 0.0);
  state_.break_time.assign(m.bars, -1.0);
  m.factor.resize(m.bars);
  visit_bar_law(bars.law_settings, [&](const auto& law) {
    for (std::size_t b = 0; b < m.bars; ++b) {
      const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
      const BarHistory h{state_.max_strain[b], 0.0};
      if (bar.broken(h)) state_.break_time[b] = 0.0;
      m.factor[b] = std::max(bar.tension_integrity(h), kResidualStiffness);
    }
  });
  m.trial_history = state_.max_strain;
  if (bars.crushable()) state_.min_strain.assign(m.bars, 0.0);
  m.trial_min_history = state_.min_strain;
  m.strain.assign(m.bars, 0.0);
  m.u.assign(m.dofs, 0.0);
  m.fint.assign(m.dofs, 0.0);
  m.u_prev.assign(m.dofs, 0.0);
  m.g_prev.assign(m.dofs, 0.0);
  m.u1.resize(free_count);
  m.rhs.resize(free_count);

  // Analyse once; check the intact structure for rigid-body modes.
  {
    double* v = m.kff.valuePtr();
    std::fill(v, v + m.kff.nonZeros(), 0.0);
    for (std::size_t b = 0; b < m.bars; ++b) {
      for (std::size_t e = m.entry_begin[b]; e < m.entry_begin[b + 1]; ++e) {
        v[m.slot[e]] += m.k0[b] * m.coef[e];
      }
    }
    m.check.compute(m.kff);
    const double ratio = m.check.info() == Eigen::Success ? m.check.pivot_ratio() : 0.0;
    if (!(ratio >= kMinPivotRatio)) {
      throw std::runtime_error(
          "quasi-static: the stiffness matrix of the intact model is singular (rigid-body modes "
          "are free): fix enough displacement components with [[boundary]] displacement = 0 "
          "(for a plate one module thick, also z at a few nodes)");
    }
  }
  cholmod_start(&m.cc);
  m.cc.print = 0;
  m.cc.supernodal = CHOLMOD_SIMPLICIAL;
  m.cc.final_ll = 0;  // LDLᵀ: what cholmod_updown modifies
  {
    cholmod_sparse a = view(m.kff);
    m.factor_L = cholmod_analyze(&a, &m.cc);
    if (m.factor_L == nullptr) throw std::runtime_error("quasi-static: CHOLMOD analysis failed");
    const int* perm = static_cast<const int*>(m.factor_L->Perm);
    m.inverse_perm.assign(static_cast<std::size_t>(free_count), 0);
    for (int k = 0; k < free_count; ++k) m.inverse_perm[static_cast<std::size_t>(perm[k])] = k;
  }
  m.old_factor = m.factor;
  visit_bar_law(bars.law_settings, [&](const auto& law) {
    for (std::size_t b = 0; b < m.bars; ++b) {
      const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
      initial_dissipation_ +=
          bar.dissipated_energy(BarHistory{state_.max_strain[b], 0.0}, bars.rest_length[b]);
    }
  });
  reading_.reaction.assign(motions_.size(), 0.0);
  reading_.displacement.assign(motions_.size() + 3 * probes_.size(), 0.0);
  measure();
  if (settings_.event_bars > 0) {
    m.committed_factor = m.factor;
    m.committed_strain = m.strain;
    m.strain_rate.assign(m.bars, 0.0);
  }
}

QuasiStaticSolver::~QuasiStaticSolver() {
  if (impl_) {
    if (impl_->factor_L != nullptr) cholmod_free_factor(&impl_->factor_L, &impl_->cc);
    cholmod_finish(&impl_->cc);
  }
}

std::size_t QuasiStaticSolver::free_dofs() const {
  return static_cast<std::size_t>(impl_->kff.rows());
}

bool QuasiStaticSolver::solve_to(double target, int& iterations, double& residual,
                                 std::size_t stop_above_fresh) {
  Impl& m = *impl_;
  const Bars& bars = net_.bars;
  const auto& C = settings_.control_nodes;
  const auto& R = settings_.control_reference;
  const int k = settings_.control_component;
  // Numeric factorisation of K_FF with the current secant ratios.
  auto refactorise = [&] {
    double* v = m.kff.valuePtr();
    std::fill(v, v + m.kff.nonZeros(), 0.0);
    for (std::size_t b = 0; b < m.bars; ++b) {
      const double kb = m.k0[b] * m.factor[b];
      for (std::size_t e = m.entry_begin[b]; e < m.entry_begin[b + 1]; ++e) {
        v[m.slot[e]] += kb * m.coef[e];
      }
    }
    cholmod_sparse a = view(m.kff);
    if (!cholmod_factorize(&a, m.factor_L, &m.cc) || m.cc.status != CHOLMOD_OK) {
      throw std::runtime_error(
          "quasi-static: the secant stiffness matrix lost positive definiteness (CHOLMOD found a "
          "non-positive pivot)");
    }
    m.old_factor = m.factor;
    m.modifications = 0;
    m.factorised = true;
  };
  // Rank-k modification of the factor for the bars whose secant ratio changed since it was last
  // factorised or modified: K += Σ Δk_b·w_b w_bᵀ, w_b = (n_b at A, −n_b at B) on the free DOFs.
  auto modify = [&](bool update) {
    std::size_t columns = 0, entries = 0;
    for (std::size_t b : m.changed) {
      const double dk = m.k0[b] * (m.factor[b] - m.old_factor[b]);
      if ((dk > 0.0) != update || dk == 0.0) continue;
      ++columns;
      entries += static_cast<std::size_t>(m.mirror_sign[b] != 0.0 ? 1 : 6);
    }
    if (columns == 0) return true;
    cholmod_sparse* c = cholmod_allocate_sparse(static_cast<std::size_t>(m.kff.rows()), columns,
                                                entries, 1, 1, 0, CHOLMOD_REAL, &m.cc);
    if (c == nullptr) throw std::runtime_error("quasi-static: out of memory (CHOLMOD)");
    int* cp = static_cast<int*>(c->p);
    int* ci = static_cast<int*>(c->i);
    double* cx = static_cast<double*>(c->x);
    int col = 0, nz = 0;
    for (std::size_t b : m.changed) {
      const double dk = m.k0[b] * (m.factor[b] - m.old_factor[b]);
      if ((dk > 0.0) != update || dk == 0.0) continue;
      const double root = std::sqrt(std::abs(dk));
      cp[col] = nz;
      std::pair<int, double> e[6];
      int count = 0;
      const std::uint32_t a = net_.bars.node_a[b], bb = net_.bars.node_b[b];
      if (m.mirror_sign[b] != 0.0) {
        const int fi = m.free_index[dof_of(a, net_.mirror_axis[b - m.first_mirror])];
        if (fi >= 0) e[count++] = {m.inverse_perm[fi], root};
      } else {
        const double n[3] = {m.nx[b], m.ny[b], m.nz[b]};
        for (int d = 0; d < 3; ++d) {
          const int fa = m.free_index[dof_of(a, d)], fb = m.free_index[dof_of(bb, d)];
          if (fa >= 0 && n[d] != 0.0) e[count++] = {m.inverse_perm[fa], root * n[d]};
          if (fb >= 0 && n[d] != 0.0) e[count++] = {m.inverse_perm[fb], -root * n[d]};
        }
      }
      // Rows in increasing order (CHOLMOD's sorted columns); an insertion sort of at most six
      // entries (std::sort on the fixed array trips GCC 12's -Warray-bounds under the sanitizers).
      for (int k2 = 1; k2 < count; ++k2) {
        for (int j2 = k2; j2 > 0 && e[j2].first < e[j2 - 1].first; --j2)
          std::swap(e[j2], e[j2 - 1]);
      }
      for (int k2 = 0; k2 < count; ++k2) {
        ci[nz] = e[k2].first;
        cx[nz] = e[k2].second;
        ++nz;
      }
      m.old_factor[b] = m.factor[b];
      ++col;
    }
    cp[col] = nz;
    const int ok = cholmod_updown(update ? 1 : 0, c, m.factor_L, &m.cc);
    cholmod_free_sparse(&c, &m.cc);
    return ok != 0 && m.cc.status == CHOLMOD_OK;
  };
  // Bring the factor to the secant ratios m.factor: nothing to do if none changed since it was
  // made (the elastic branch, a step that only unloads); otherwise update/downdate the changed
  // bars, or refactorise where many changed or when it is due.
  auto bring_factor = [&] {
    if (!m.factorised) {
      refactorise();
      return;
    }
    m.changed.clear();
    for (std::size_t b = 0; b < m.bars; ++b) {
      if (m.factor[b] != m.old_factor[b]) m.changed.push_back(b);
    }
    if (m.changed.empty()) return;
    // Many bars at once (a cascade of breaking bars): refactorise, cheaper than many updates and
    // exact where downdates would take the factor towards a nearly singular matrix.
    if (m.modifications + 1 >= kModificationsPerRefactorisation || m.changed.size() > m.bars / 10) {
      refactorise();
    } else if (!modify(true) || !modify(false)) {
      refactorise();  // a downdate that lost definiteness to round-off: start afresh
    } else {
      ++m.modifications;
    }
  };
  bring_factor();
  // Anderson state: the excess h that built the current factor.
  auto excess = [&](std::size_t b, double history) {
    const double ep = bars.peak_strain[b];
    return history > ep ? (history - ep) / ep : 0.0;
  };
  m.h_in.resize(m.bars);
  m.h_out.resize(m.bars);
  m.f_prev.assign(m.bars, 0.0);
  m.g_mix_prev.assign(m.bars, 0.0);
  for (std::size_t b = 0; b < m.bars; ++b) m.h_in[b] = excess(b, m.trial_history[b]);
  m.df.resize(kAndersonDepth);
  m.dg.resize(kAndersonDepth);
  for (int i = 0; i < kAndersonDepth; ++i) {
    m.df[i].resize(m.bars);
    m.dg[i].resize(m.bars);
  }
  m.anderson_count = 0;
  m.anderson_oldest = 0;
  double best_residual = std::numeric_limits<double>::infinity();
  cholmod_dense* rhs_dense =
      cholmod_allocate_dense(static_cast<std::size_t>(m.kff.rows()), 1,
                             static_cast<std::size_t>(m.kff.rows()), CHOLMOD_REAL, &m.cc);
  struct DenseGuard {
    cholmod_dense*& d;
    cholmod_common& c;
    ~DenseGuard() { cholmod_free_dense(&d, &c); }
  } guard{rhs_dense, m.cc};
  for (int it = 0; it < settings_.max_iterations; ++it) {
    ++iterations;
    // Right-hand side for λ = 1 with the current secant ratios.
    for (Eigen::Index i = 0; i < m.rhs.size(); ++i) m.rhs[i] = 0.0;
    for (std::size_t d = 0; d < m.dofs; ++d) {
      if (m.free_index[d] >= 0) m.rhs[m.free_index[d]] = m.pattern_f[d];
    }
    for (std::size_t b = 0; b < m.bars; ++b) {
      if (m.rhs_begin[b] == m.rhs_begin[b + 1]) continue;
      const double kb = m.k0[b] * m.factor[b];
      for (std::size_t e = m.rhs_begin[b]; e < m.rhs_begin[b + 1]; ++e) {
        m.rhs[m.rhs_row[e]] -= kb * m.rhs_value[e];
      }
    }
    std::copy(m.rhs.data(), m.rhs.data() + m.rhs.size(), static_cast<double*>(rhs_dense->x));
    cholmod_dense* x = cholmod_solve(CHOLMOD_A, m.factor_L, rhs_dense, &m.cc);
    if (x == nullptr) throw std::runtime_error("quasi-static: CHOLMOD solve failed");
    std::copy(static_cast<double*>(x->x), static_cast<double*>(x->x) + m.u1.size(), m.u1.data());
    cholmod_free_dense(&x, &m.cc);
    // λ from the control.
    auto mean_u1 = [&](const std::vector<std::uint32_t>& set) {
      double s = 0.0;
      for (std::uint32_t n : set) {
        const int d = dof_of(n, k);
        s += m.free_index[d] >= 0 ? m.u1[m.free_index[d]] : m.pattern_u[d];
      }
      return s / static_cast<double>(set.size());
    };
    const double c1 = mean_u1(C) - (R.empty() ? 0.0 : mean_u1(R));
    if (!std::isfinite(c1) || std::abs(c1) < 1e-300) {
      throw std::runtime_error(
          "quasi-static: the loading pattern does not move the control (its value stays 0): "
          "check quasi_static.control_nodes, control_reference and control_component");
    }
    m.lambda = target / c1;
    for (std::size_t d = 0; d < m.dofs; ++d) {
      m.u[d] = m.free_index[d] >= 0 ? m.lambda * m.u1[m.free_index[d]] : m.lambda * m.pattern_u[d];
    }
    // Strains, trial history, new secant ratios, internal forces of the law.
    std::fill(m.fint.begin(), m.fint.end(), 0.0);
    double change = 0.0;
    visit_bar_law(bars.law_settings, [&](const auto& law) {
      constexpr bool crush = std::decay_t<decltype(law)>::kMinStrain;
      for (std::size_t b = 0; b < m.bars; ++b) {
        const std::uint32_t a = bars.node_a[b], c = bars.node_b[b];
        double eps;
        if (m.mirror_sign[b] != 0.0) {
          const int d = dof_of(a, net_.mirror_axis[b - m.first_mirror]);
          eps = m.mirror_sign[b] * m.u[d] * bars.inverse_rest_length[b];
        } else {
          const std::size_t ia = 3 * static_cast<std::size_t>(a),
                            ic = 3 * static_cast<std::size_t>(c);
          eps = (m.nx[b] * (m.u[ic] - m.u[ia]) + m.ny[b] * (m.u[ic + 1] - m.u[ia + 1]) +
                 m.nz[b] * (m.u[ic + 2] - m.u[ia + 2])) *
                bars.inverse_rest_length[b];
        }
        m.strain[b] = eps;
        const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
        const double history = std::max(state_.max_strain[b], eps);
        m.trial_history[b] = history;
        // Compressive failure: the secant from the trial ε_min (not Anderson-mixed: the plain
        // iterate).
        double min_history = 0.0;
        if constexpr (crush) {
          min_history = std::min(state_.min_strain[b], eps);
          m.trial_min_history[b] = min_history;
        }
        // The secant of the current branch; an intact bar in compression stays at full EA.
        const double secant = bar.secant_ratio(eps, BarHistory{history, min_history});
        const double s = eps > 0.0 || crush ? std::max(secant, kResidualStiffness) : secant;
        change = std::max(change, std::abs(s - m.factor[b]));
        m.factor[b] = s;
        const double force = m.k0[b] * s * eps * bars.rest_length[b];  // = EA·s·ε
        if (m.mirror_sign[b] != 0.0) {
          m.fint[dof_of(a, net_.mirror_axis[b - m.first_mirror])] += m.mirror_sign[b] * force;
        } else {
          const std::size_t ia = 3 * static_cast<std::size_t>(a),
                            ic = 3 * static_cast<std::size_t>(c);
          m.fint[ia] -= force * m.nx[b];
          m.fint[ia + 1] -= force * m.ny[b];
          m.fint[ia + 2] -= force * m.nz[b];
          m.fint[ic] += force * m.nx[b];
          m.fint[ic + 1] += force * m.ny[b];
          m.fint[ic + 2] += force * m.nz[b];
        }
      }
    });
    // Out-of-balance of the law's forces at the free DOFs.
    double r2 = 0.0, f2 = 0.0;
    for (std::size_t d = 0; d < m.dofs; ++d) {
      f2 += m.fint[d] * m.fint[d];
      if (m.free_index[d] < 0) continue;
      const double r = m.fint[d] - m.lambda * m.pattern_f[d];
      r2 += r * r;
    }
    residual = f2 > 0.0 ? std::sqrt(r2 / f2) : std::sqrt(r2);
    // Event steps: a trial in which more bars than allowed pass their peak will be split; its
    // first iterate already says where (event_steps_to), so the iteration stops here.
    if (stop_above_fresh != kNoStop) {
      std::size_t fresh = 0;
      for (std::size_t b = 0; b < m.bars; ++b) fresh += passes_peak_in_trial(b);
      if (fresh > stop_above_fresh) return false;
    }
    if (residual <= settings_.tolerance || change == 0.0) return true;
    // Anderson step on the softening excess: g = G(h_in) (this iteration's trial history),
    // f = g − h_in; the next iterate mixes the last differences so that the linearised residual
    // is smallest.  Reset to the plain iteration when the residual grows (a branch switch).
    const bool reset = residual > 2.0 * best_residual;
    if (reset) m.anderson_count = 0;
    best_residual = std::min(best_residual, residual);
    for (std::size_t b = 0; b < m.bars; ++b) m.h_out[b] = excess(b, m.trial_history[b]);
    if (it > 0 && !reset) {
      // The new difference column replaces the oldest once the ring is full.
      std::size_t slot;
      if (m.anderson_count < static_cast<std::size_t>(kAndersonDepth)) {
        slot = (m.anderson_oldest + m.anderson_count) % kAndersonDepth;
        ++m.anderson_count;
      } else {
        slot = m.anderson_oldest;
        m.anderson_oldest = (m.anderson_oldest + 1) % kAndersonDepth;
      }
      std::vector<double>& dfk = m.df[slot];
      std::vector<double>& dgk = m.dg[slot];
      for (std::size_t b = 0; b < m.bars; ++b) {
        const double f = m.h_out[b] - m.h_in[b];
        dfk[b] = f - m.f_prev[b];
        dgk[b] = m.h_out[b] - m.g_mix_prev[b];
      }
    }
    for (std::size_t b = 0; b < m.bars; ++b) {
      m.f_prev[b] = m.h_out[b] - m.h_in[b];
      m.g_mix_prev[b] = m.h_out[b];
    }
    std::vector<double>& h_next = m.h_in;
    h_next = m.h_out;
    const std::size_t depth = m.anderson_count;
    // Column i of the mixing, oldest first.
    auto column = [&](std::size_t i) { return (m.anderson_oldest + i) % kAndersonDepth; };
    if (depth > 0) {
      // Normal equations (ΔFᵀΔF + δI) γ = ΔFᵀ f, δ a relative 1e-10 of the diagonal.
      double a[kAndersonDepth][kAndersonDepth] = {}, r[kAndersonDepth] = {};
      for (std::size_t i = 0; i < depth; ++i) {
        for (std::size_t j = 0; j <= i; ++j) {
          double sum = 0.0;
          for (std::size_t b = 0; b < m.bars; ++b) sum += m.df[column(i)][b] * m.df[column(j)][b];
          a[i][j] = a[j][i] = sum;
        }
        double sum = 0.0;
        for (std::size_t b = 0; b < m.bars; ++b) sum += m.df[column(i)][b] * m.f_prev[b];
        r[i] = sum;
      }
      for (std::size_t i = 0; i < depth; ++i) a[i][i] *= 1.0 + 1e-10;
      // Gaussian elimination without pivoting on the SPD system.
      double gamma[kAndersonDepth] = {};
      bool ok = true;
      for (std::size_t i = 0; i < depth && ok; ++i) {
        if (!(a[i][i] > 0.0)) {
          ok = false;
          break;
        }
        for (std::size_t j = i + 1; j < depth; ++j) {
          const double q = a[j][i] / a[i][i];
          for (std::size_t k2 = i; k2 < depth; ++k2) a[j][k2] -= q * a[i][k2];
          r[j] -= q * r[i];
        }
      }
      if (ok) {
        for (std::size_t i = depth; i-- > 0;) {
          double sum = r[i];
          for (std::size_t j = i + 1; j < depth; ++j) sum -= a[i][j] * gamma[j];
          gamma[i] = sum / a[i][i];
        }
        for (std::size_t b = 0; b < m.bars; ++b) {
          double h = m.h_out[b];
          for (std::size_t i = 0; i < depth; ++i) h -= gamma[i] * m.dg[column(i)][b];
          // Never less softening than the plain iterate: the secant iteration climbs towards
          // the stable equilibrium, and an extrapolation that retreats from it converges to the
          // unstable one with less damage (measured on cases/06: 224 N instead of the explicit
          // run's 97 N at CMOD 0.15 mm).
          h_next[b] = std::max(h, m.h_out[b]);
        }
      }
    }
    // Secant ratios of the next solve from the mixed iterate (compression: full EA).
    visit_bar_law(bars.law_settings, [&](const auto& law) {
      for (std::size_t b = 0; b < m.bars; ++b) {
        if (m.strain[b] <= 0.0) continue;
        const double ep = bars.peak_strain[b];
        const double history = h_next[b] > 0.0 ? ep * (1.0 + h_next[b]) : m.trial_history[b];
        const auto bar = law.at(bars.stiffness[b], ep, bars.ultimate_strain[b]);
        m.factor[b] = std::max(bar.tension_integrity(BarHistory{history, 0.0}), kResidualStiffness);
      }
    });
    bring_factor();
  }
  return false;
}

void QuasiStaticSolver::commit(double target) {
  Impl& m = *impl_;
  const Bars& bars = net_.bars;
  const double pseudo_time = target / settings_.final_control;
  visit_bar_law(bars.law_settings, [&](const auto& law) {
    for (std::size_t b = 0; b < m.bars; ++b) {
      const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
      const bool was_broken = bar.broken(BarHistory{state_.max_strain[b], 0.0});
      state_.max_strain[b] = m.trial_history[b];
      if (!state_.min_strain.empty()) state_.min_strain[b] = m.trial_min_history[b];
      if (!was_broken && bar.broken(BarHistory{state_.max_strain[b], 0.0})) {
        state_.break_time[b] = pseudo_time;
      }
      state_.bar_force[b] = m.k0[b] * m.factor[b] * m.strain[b] * bars.rest_length[b];
      state_.bar_length[b] = bars.rest_length[b] * (1.0 + m.strain[b]);
    }
  });
  for (std::size_t i = 0; i < m.nodes; ++i) {
    state_.x[i] = net_.nodes.x[i] + m.u[3 * i];
    state_.y[i] = net_.nodes.y[i] + m.u[3 * i + 1];
    state_.z[i] = net_.nodes.z[i] + m.u[3 * i + 2];
  }
  // External work, trapezoidal: g = F_int on prescribed DOFs (reaction + applied force there),
  // λ·f on free loaded DOFs.
  double dw = 0.0;
  for (std::size_t d = 0; d < m.dofs; ++d) {
    if (!m.loaded[d] && m.free_index[d] >= 0) continue;
    const double g = m.free_index[d] >= 0 ? m.lambda * m.pattern_f[d] : m.fint[d];
    dw += 0.5 * (m.g_prev[d] + g) * (m.u[d] - m.u_prev[d]);
    m.g_prev[d] = g;
    m.u_prev[d] = m.u[d];
  }
  state_.integrals.external_work += dw;
  state_.integrals.max_external_work =
      std::max(state_.integrals.max_external_work, std::abs(state_.integrals.external_work));
  state_.time = pseudo_time;
}

void QuasiStaticSolver::measure() {
  Impl& m = *impl_;
  const Bars& bars = net_.bars;
  double stored = 0.0, dissipated = 0.0;
  visit_bar_law(bars.law_settings, [&](const auto& law) {
    using Law = std::decay_t<decltype(law)>;
    for (std::size_t b = 0; b < m.bars; ++b) {
      const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
      const BarHistory h = bar_history<Law>(state_, b);
      stored += bar.stored_energy(m.strain[b], h, bars.rest_length[b]);
      dissipated += bar.dissipated_energy(h, bars.rest_length[b]);
    }
  });
  ledger_ = EnergyLedger{};
  ledger_.time = state_.time;
  ledger_.external_work = state_.integrals.external_work;
  ledger_.elastic = stored;
  ledger_.fracture = ledger_.external_work - stored;
  ledger_.fracture_law = dissipated - initial_dissipation_;
  ledger_.max_external_work = state_.integrals.max_external_work;
  reading_.time = state_.time;
  for (std::size_t i = 0; i < motions_.size(); ++i) {
    const PrescribedMotion& pm = motions_[i];
    double r = 0.0, u = 0.0;
    for (std::uint32_t n : pm.nodes) {
      const int d = dof_of(n, pm.component);
      r += m.fint[d] - m.lambda * m.pattern_f[d];
      u += m.u[d];
    }
    reading_.reaction[i] = r;
    reading_.displacement[i] = u / static_cast<double>(pm.nodes.size());
  }
  for (std::size_t p = 0; p < probes_.size(); ++p) {
    for (int c = 0; c < 3; ++c) {
      double u = 0.0;
      for (std::uint32_t n : probes_[p].nodes) u += m.u[dof_of(n, c)];
      reading_.displacement[motions_.size() + 3 * p + c] =
          u / static_cast<double>(probes_[p].nodes.size());
    }
  }
}

QuasiStaticStep QuasiStaticSolver::advance() {
  Impl& m = *impl_;
  QuasiStaticStep rec;
  rec.step = step_ + 1;
  const double end = settings_.final_control * static_cast<double>(step_ + 1) /
                     static_cast<double>(settings_.steps);
  double residual = 0.0;
  if (settings_.event_bars <= 0) {
    rec.converged = solve_to(end, rec.iterations, residual);
    commit(end);
  } else {
    rec.converged = event_steps_to(end, rec.iterations, residual);
  }
  rec.residual = residual;
  ++step_;
  state_.step = step_;
  measure();
  rec.load_factor = m.lambda;
  rec.control = end;
  return rec;
}

bool QuasiStaticSolver::passes_peak_in_trial(std::size_t b) const {
  const double peak = net_.bars.peak_strain[b];
  return state_.max_strain[b] <= peak && impl_->trial_history[b] > peak;
}

bool QuasiStaticSolver::event_steps_to(double end, int& iterations, double& residual) {
  Impl& m = *impl_;
  const Bars& bars = net_.bars;
  const auto k = static_cast<std::size_t>(settings_.event_bars);
  // Each sub-step ends where the linear prediction puts the next event (the k-th bar reaching
  // its peak strain), so the committed states sample the load just before and just after each
  // event.  A sub-step is never shorter than kShortest of the final control: bars that peak
  // within it are one event (a cascade at a fixed control, or bars peaking together in a
  // symmetric structure), solved at one control value.  A trial in which more than k bars peak
  // is split where the prediction puts the k-th (kPredictedSplits times), then halved, at most
  // kMaxSplits times in all.
  constexpr double kShortest = 1e-5;
  constexpr int kMaxSplits = 40;
  constexpr int kPredictedSplits = 3;
  const double shortest = kShortest * std::abs(settings_.final_control);
  const double direction = end >= m.committed_control ? 1.0 : -1.0;
  // The k-th smallest of m.event_fraction: where the k-th bar reaches its peak strain.
  auto kth_fraction = [&] {
    std::nth_element(m.event_fraction.begin(), m.event_fraction.begin() + (k - 1),
                     m.event_fraction.end());
    return m.event_fraction[k - 1];
  };
  bool converged = true;
  for (;;) {
    const double from = m.committed_control;
    double goal = end;
    // Predicted next events: each bar below its peak strain reaches it, at the strain rate of the
    // last committed sub-step, after (ε_p − ε)/rate of control.
    if (m.have_rate) {
      m.event_fraction.clear();
      const double length = std::abs(end - from);
      for (std::size_t b = 0; b < m.bars; ++b) {
        const double peak = bars.peak_strain[b];
        if (state_.max_strain[b] > peak) continue;
        const double rate = m.strain_rate[b] * direction;
        if (rate <= 0.0) continue;
        const double to_peak = (peak - m.committed_strain[b]) / rate;
        if (to_peak < length) m.event_fraction.push_back(std::max(to_peak, 0.0) / length);
      }
      if (m.event_fraction.size() >= k) {
        const double f = kth_fraction();
        goal = from + direction * std::max(f * std::abs(end - from), shortest);
      }
      if (direction * (goal - end) > 0.0) goal = end;
    }
    int splits = 0;
    bool last_split = false;  // the trial is at the shortest sub-step: accepted as it is
    for (;;) {
      int its = 0;
      const bool may_split = splits < kMaxSplits && !last_split;
      const bool ok = solve_to(goal, its, residual, may_split ? k : kNoStop);
      iterations += its;
      // Bars that pass their peak strain in this trial for the first time, and the fraction of
      // the sub-step at which each reaches it, linear between the committed and trial strains.
      m.event_fraction.clear();
      for (std::size_t b = 0; b < m.bars; ++b) {
        if (!passes_peak_in_trial(b)) continue;
        const double peak = bars.peak_strain[b];
        const double e0 = m.committed_strain[b], e1 = m.strain[b];
        m.event_fraction.push_back(e1 > e0 ? std::clamp((peak - e0) / (e1 - e0), 0.0, 1.0) : 0.0);
      }
      double split = 1.0;
      if (m.event_fraction.size() > k && may_split) {
        // The linear prediction first; where bars interact (a cascade) it may not separate the
        // events: then halving, down to the shortest sub-step.
        split = splits < kPredictedSplits ? kth_fraction() : 0.5;
        const double length = std::abs(goal - from);
        if (split < 1.0 && split * length < shortest) {
          split = std::min(1.0, shortest / length);
          last_split = true;
        }
        if (split >= 1.0) {
          // Nothing to split (the sub-step is the shortest): this trial stopped at its first
          // iterates, so it is solved again, to convergence.
          last_split = true;
          continue;
        }
      }
      if (split >= 1.0) {
        converged = converged && ok;
        break;
      }
      m.factor = m.committed_factor;  // the next trial starts from the committed state
      goal = from + split * (goal - from);
      ++splits;
    }
    commit(goal);
    const double inverse = 1.0 / (goal - from);
    for (std::size_t b = 0; b < m.bars; ++b) {
      m.strain_rate[b] = (m.strain[b] - m.committed_strain[b]) * inverse;
    }
    m.have_rate = true;
    m.committed_factor = m.factor;
    m.committed_strain = m.strain;
    m.committed_control = goal;
    if (goal == end) return converged;
  }
}

std::vector<double> QuasiStaticSolver::bar_damage() const {
  return bar_law_damage(net_.bars, state_);
}

std::size_t QuasiStaticSolver::crushed_bar_count() const {
  return count_crushed_bars(net_.bars, state_);
}

std::size_t QuasiStaticSolver::broken_bar_count() const {
  std::size_t count = 0;
  for (std::size_t b = 0; b < net_.bars.size(); ++b) {
    count += state_.max_strain[b] >= net_.bars.ultimate_strain[b];
  }
  return count;
}

}  // namespace ldem
