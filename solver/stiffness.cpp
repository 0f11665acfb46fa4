#include "stiffness.hpp"

#include "cholmod_llt.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ldem {
namespace {

using SpMat = Eigen::SparseMatrix<double>;

}  // namespace

SpMat assemble_stiffness(const Network& net, const std::vector<double>* max_strain) {
  const Bars& bars = net.bars;
  const Nodes& x = net.nodes;
  if (max_strain != nullptr && max_strain->size() != bars.size()) {
    throw std::invalid_argument("assemble_stiffness: max_strain has " +
                                std::to_string(max_strain->size()) + " entries for " +
                                std::to_string(bars.size()) + " bars");
  }
  const auto dofs = static_cast<Eigen::Index>(3 * x.size());
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(36 * bars.size());
  const std::size_t first_mirror = net.first_mirror_bar();
  // The law's tension integrity per bar, the law chosen once (law_registry.hpp).
  std::vector<double> integrities;
  if (max_strain != nullptr) {
    integrities.resize(bars.size());
    visit_bar_law(bars.law_settings, [&](const auto& law) {
      for (std::size_t b = 0; b < bars.size(); ++b) {
        const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
        integrities[b] = bar.tension_integrity(BarHistory{(*max_strain)[b], 0.0});
      }
    });
  }
  for (std::size_t b = 0; b < bars.size(); ++b) {
    const double integrity = max_strain == nullptr ? 1.0 : integrities[b];
    if (integrity == 0.0) continue;
    const double k = bars.stiffness[b] / bars.rest_length[b] * integrity;
    const std::uint32_t na = bars.node_a[b], nb = bars.node_b[b];
    const int ia = 3 * static_cast<int>(na), ib = 3 * static_cast<int>(nb);
    if (b >= first_mirror && bars.kind[b] == BarKind::mirror) {
      // Half of a bar across a mirror plane: a spring from the node to the fixed plane, along
      // the plane normal (network.hpp).
      const int axis = net.mirror_axis[b - first_mirror];
      triplets.emplace_back(ia + axis, ia + axis, k);
      continue;
    }
    if (na == nb) {
      throw std::invalid_argument("assemble_stiffness: bar " + std::to_string(b) + " joins node " +
                                  std::to_string(na) + " to itself");
    }
    double n[3] = {x.x[nb] - x.x[na], x.y[nb] - x.y[na], x.z[nb] - x.z[na]};
    const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& c : n) c /= length;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        const double v = k * n[r] * n[c];
        triplets.emplace_back(ia + r, ia + c, v);
        triplets.emplace_back(ib + r, ib + c, v);
        triplets.emplace_back(ia + r, ib + c, -v);
        triplets.emplace_back(ib + r, ia + c, -v);
      }
  }
  SpMat K(dofs, dofs);
  K.setFromTriplets(triplets.begin(), triplets.end());
  return K;
}

StaticSolution solve_static(const SpMat& K, const std::vector<std::pair<int, double>>& prescribed,
                            const Eigen::VectorXd& f) {
  const Eigen::Index n = K.rows();
  if (K.cols() != n || f.size() != n) {
    throw std::invalid_argument("solve_static: K is " + std::to_string(K.rows()) + " x " +
                                std::to_string(K.cols()) + " and f has " +
                                std::to_string(f.size()) + " entries");
  }
  // Partition: free_index[i] = position of DOF i among the free DOFs, or −1 if prescribed.
  std::vector<int> free_index(static_cast<std::size_t>(n), 0);
  std::vector<char> is_fixed(static_cast<std::size_t>(n), 0);
  StaticSolution sol;
  sol.u = Eigen::VectorXd::Zero(n);
  for (const auto& [dof, value] : prescribed) {
    if (dof < 0 || dof >= n) {
      throw std::invalid_argument("solve_static: prescribed DOF " + std::to_string(dof) +
                                  " outside [0, " + std::to_string(n) + ")");
    }
    if (is_fixed[dof] && sol.u[dof] != value) {
      throw std::invalid_argument("solve_static: DOF " + std::to_string(dof) +
                                  " prescribed twice with different values");
    }
    is_fixed[dof] = 1;
    sol.u[dof] = value;
  }
  int free_count = 0;
  for (Eigen::Index i = 0; i < n; ++i) free_index[i] = is_fixed[i] ? -1 : free_count++;

  // K_FF (lower triangle only: all CHOLMOD reads) and rhs = f_F − K_FP u_P, in one sweep over K.
  Eigen::VectorXd rhs(free_count);
  for (Eigen::Index i = 0; i < n; ++i)
    if (!is_fixed[i]) rhs[free_index[i]] = f[i];
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(K.nonZeros() / 2 + n));
  for (Eigen::Index j = 0; j < K.outerSize(); ++j) {
    const int fj = free_index[j];
    for (SpMat::InnerIterator it(K, j); it; ++it) {
      const int fi = free_index[it.row()];
      if (fi < 0) continue;
      if (fj >= 0) {
        if (fi >= fj) triplets.emplace_back(fi, fj, it.value());
      } else {
        rhs[fi] -= it.value() * sol.u[j];
      }
    }
  }

  if (free_count > 0) {
    SpMat kff(free_count, free_count);
    kff.setFromTriplets(triplets.begin(), triplets.end());
    CheckedLLT llt;
    llt.compute(kff);
    if (llt.info() != Eigen::Success) {
      throw std::runtime_error(
          "solve_static: stiffness matrix not positive definite (CHOLMOD found a non-positive "
          "pivot): remove the rigid-body modes, or a node has no intact bars left");
    }
    const double ratio = llt.pivot_ratio();
    if (!(ratio >= kMinPivotRatio)) {
      std::ostringstream msg;
      msg << "solve_static: stiffness matrix singular to working precision (min/max Cholesky "
             "pivot "
          << ratio << " < " << kMinPivotRatio
          << "): remove the rigid-body modes, or a node has no intact bars left";
      throw std::runtime_error(msg.str());
    }
    const Eigen::VectorXd uf = llt.solve(rhs);
    if (llt.info() != Eigen::Success || !uf.allFinite()) {
      throw std::runtime_error("solve_static: CHOLMOD solve failed");
    }
    for (Eigen::Index i = 0; i < n; ++i)
      if (!is_fixed[i]) sol.u[i] = uf[free_index[i]];
    const Eigen::VectorXd residual = kff.selfadjointView<Eigen::Lower>() * uf - rhs;
    const double rhs_norm = rhs.norm();
    sol.relative_residual = rhs_norm > 0.0 ? residual.norm() / rhs_norm : residual.norm();
  }

  const Eigen::VectorXd r = K * sol.u - f;
  sol.reaction = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i)
    if (is_fixed[i]) sol.reaction[i] = r[i];
  return sol;
}

}  // namespace ldem
