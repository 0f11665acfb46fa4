#pragma once
// Linear statics of a bar network: the stiffness matrix on the reference configuration and a
// direct solve with prescribed displacements.  For elasticity checks (tests/lattice/
// elasticity_test.cpp), quasi-static initial states and small-strain post-processing; the dynamic
// integrator never builds a matrix.
//
// Stiffness.  A bar between nodes a and b with rest length L0, rigidity EA and unit vector
// n = (x_b − x_a)/|x_b − x_a| on the reference positions adds, with k = (EA/L0)·integrity,
//   K_aa += k·n nᵀ,  K_bb += k·n nᵀ,  K_ab = K_ba −= k·n nᵀ        (DOF of node i, axis d: 3i + d)
// the small-displacement linearisation of F = EA·ε along the bar (no geometric stiffness: the
// reference configuration is unstressed).  A mirror bar (the half of a bar across a symmetry
// plane, network.hpp) is a spring k from its node to the fixed plane: it adds k to the node's DOF
// normal to the plane.  `integrity` is the secant-stiffness ratio of the bar law
// (RochaBilinear::integrity) for the history variable ε_max: 1 for an intact bar, 0 for a broken
// one.  The assembly is linear, so it cannot tell tension from compression: it uses the secant
// (damaged) stiffness for both.  The nonlinear law is different in compression — there a damaged
// or broken bar carries the full EA·ε — so this matrix is exact for intact bars, and for damaged
// bars only as long as they stay in tension.
//
// Solve.  K u = f with some DOFs prescribed, by elimination: with F the free and P the
// prescribed DOFs, K_FF u_F = f_F − K_FP u_P, factorised by CHOLMOD's supernodal Cholesky.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <utility>
#include <vector>

#include "../network/network.hpp"

namespace ldem {

// The 3N × 3N symmetric stiffness matrix (both triangles stored).  `max_strain`, if given, holds
// the history variable ε_max per bar (size = bars); without it every bar is intact.
// Throws std::invalid_argument if max_strain has the wrong size.
Eigen::SparseMatrix<double> assemble_stiffness(const Network& net,
                                               const std::vector<double>* max_strain = nullptr);

struct StaticSolution {
  Eigen::VectorXd u;  // displacements, all DOFs (the prescribed ones hold their values)
  // Reactions: at prescribed DOFs the force the constraint exerts on the node, (K u − f)_P;
  // 0 at free DOFs.
  Eigen::VectorXd reaction;
  // ‖K_FF u_F − (f_F − K_FP u_P)‖ / ‖f_F − K_FP u_P‖ (0 when the right-hand side is 0).
  double relative_residual = 0.0;
};

// Solves K u = f for the free DOFs with u fixed at the given values on the prescribed DOFs
// (each pair is (DOF, value)).  K must be symmetric (the lower triangle is used).  A DOF listed
// twice must carry the same value.
// Throws std::invalid_argument on bad sizes, DOFs out of range or conflicting values, and
// std::runtime_error if K_FF is singular or not positive definite (rigid-body modes not removed,
// a node left without intact bars): CHOLMOD reports a non-positive pivot, or the pivots span more
// than a factor 1e10 (reciprocal pivot ratio below kMinPivotRatio).
StaticSolution solve_static(const Eigen::SparseMatrix<double>& K,
                            const std::vector<std::pair<int, double>>& prescribed_dofs,
                            const Eigen::VectorXd& f);

// Smallest accepted min(pivot)/max(pivot) of the Cholesky factor of K_FF (cholmod_rcond).  Measured
// on cubic lattices: a rigid-body mode left in gives a round-off pivot of 4e-14 (11k DOF) to 8e-14
// (40k DOF) of the largest, when CHOLMOD does not already find it non-positive; well-posed models
// stay far above the threshold: 0.04–0.06 for blocks clamped on one face, 1e-5 for a 100×100×1
// plate and 8e-8 for a 200×4×1 cantilever clamped on one end.  Much more slender structures
// (~1000:1) are ill-conditioned in linear statics anyway and are refused.
inline constexpr double kMinPivotRatio = 1e-10;

}  // namespace ldem
