#pragma once
// Quasi-static loading of a bar network: the route for slow laboratory tests (bending, splitting,
// plates pulled at mm/min), where the explicit integrator would need millions of steps.
//
// The same network and the same bar law (RochaBilinear) as the explicit solver, in small strain
// on the reference configuration:
//
//   ε_b = n_b·(u_{b,B} − u_{b,A}) / L0_b,       F_b = law.force(ε_b, ε_max,b)  (secant branch)
//
// Loading.  One proportional pattern scaled by a load factor λ: every prescribed displacement
// component u_d = λ·p_d (p_d = 0 for a support) and every applied force f = λ·f_pattern.
// Indirect control.  λ is not prescribed: a *control* quantity
//   c(u) = mean_{i ∈ C} u_i,k − mean_{i ∈ R} u_i,k     (R optional: then c is a mean displacement)
// is increased in equal steps to its final value, and λ is found so that c(u) hits each target.
// With an opening across a crack as c (a CMOD), the softening branch is followed past the peak
// even where the load-point deflection snaps back.
//
// Equilibrium by secant iteration (the classical scheme for damage models, e.g. Rots 1988 §3),
// accelerated by Anderson mixing of the bars' softening (never below the plain iterate, which
// climbs towards the stable equilibrium):
// with the bars' secant stiffnesses frozen, the network is linear, u = λ·u₁ with K_s u₁ = pattern,
// and λ = c_target / c(u₁) exactly.  The strains of u update the trial history
// ε_max = max(ε_max,committed, ε) and with it the secant stiffness (compression always carries the
// full EA, as in the law).  Repeat until the out-of-balance force of the true law,
// ‖F_int(u) − λ f‖ over the free DOFs, falls below `tolerance`·‖F_int(u)‖; then commit.  The
// secant matrix stays symmetric positive definite (no negative tangent), so CHOLMOD's Cholesky
// factor applies; the sparsity pattern is analysed once and only refactorised numerically.
//
// A broken bar keeps a residual stiffness kResidualStiffness·EA in the solve, so a piece that
// detaches does not make K singular; its force, at most 1e-8 of the intact bar's at equal strain,
// is part of the equilibrium and negligible in every output.
//
// Energy ledger (the same terms as the explicit ledger, without kinetic and damping energy):
//   W = Σ_steps ½(R_{n−1} + R_n)·(u_n − u_{n−1}) over the loaded DOFs (trapezoidal),
//   U = Σ_bars stored energy, fracture = W − U, fracture_law = Σ_bars dissipated energy.
// For converged equilibrium states W − U approaches fracture_law as the steps shrink.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "../network/network.hpp"
#include "boundary.hpp"
#include "energy_ledger.hpp"
#include "simulation.hpp"
#include "state.hpp"

namespace ldem {

struct QuasiStaticSettings {
  int steps = 100;  // equal increments of the control value
  // Secant iterations per step (Anderson-accelerated, quasi_static.cpp).  A step still out of
  // balance after them is accepted and reported (QuasiStaticStep::converged, residual): where a
  // bar snaps (a local instability the control cannot hold) the fixed point runs away slowly and
  // the cascade finishes over the following steps.  On cases/06 (100 steps) 3 steps are accepted
  // so, and the curve stays within 2% RMS of slow explicit loading
  // (validation/quasi_static/compare_explicit.py).
  int max_iterations = 100;
  double tolerance = 1e-4;  // relative out-of-balance force at convergence
  // Event steps: when k > 0, a step in which more than k bars would pass their peak strain is
  // split where the k-th is predicted to reach it (quasi_static.cpp, event_steps_to), so that
  // the bars soften one event at a time whatever the increment; each sub-step is committed, the
  // outputs keep one record per step.  0: equal increments only.  With a coarse lattice the
  // branch a softening structure follows can otherwise depend on the increment
  // (validation/quasi_static/event_steps: with a tight tolerance, 1.3 % against 12 %).
  int event_bars = 0;
  std::vector<std::uint32_t> control_nodes, control_reference;  // C and R (R may be empty)
  int control_component = 0;
  double final_control = 0.0;                                // [m], ≠ 0
  std::array<bool, 3> fixed_component{false, false, false};  // plane strain: z fixed everywhere
};

inline constexpr double kResidualStiffness = 1e-8;

// One committed step.
struct QuasiStaticStep {
  int step = 0;
  double load_factor = 0.0;
  double control = 0.0;
  int iterations = 0;     // secant iterations of the step
  double residual = 0.0;  // relative out-of-balance force at the end of the step
  bool converged = true;  // false when the step was accepted after max_iterations
};

class QuasiStaticSolver {
 public:
  // Throws std::invalid_argument naming the problem: a velocity motion (only displacements and
  // forces can be scaled), an empty control set, a control that the loading pattern does not move,
  // a pattern with nothing to scale.  Throws std::runtime_error if the stiffness matrix is
  // singular (rigid-body modes left free).
  QuasiStaticSolver(const Network& net, QuasiStaticSettings settings,
                    std::vector<PrescribedMotion> motions, std::vector<AppliedForce> forces,
                    std::vector<Probe> probes);
  ~QuasiStaticSolver();
  QuasiStaticSolver(const QuasiStaticSolver&) = delete;
  QuasiStaticSolver& operator=(const QuasiStaticSolver&) = delete;

  // Takes the next step of the control (steps() in all); returns its record.
  QuasiStaticStep advance();
  [[nodiscard]] bool finished() const { return step_ >= settings_.steps; }

  // The state in the explicit solver's layout (positions x = X + u, zero velocities, history,
  // break "time" = pseudo-time step/steps of the step a bar broke in), for the shared writers
  // and the fracture post-processing.
  [[nodiscard]] const State& state() const { return state_; }
  [[nodiscard]] const EnergyLedger& ledger() const { return ledger_; }
  [[nodiscard]] const Reading& reading() const { return reading_; }
  [[nodiscard]] std::vector<double> bar_damage() const;
  [[nodiscard]] std::size_t broken_bar_count() const;
  // Bars crushed for good in compression (ε_min ≤ ε_rc); 0 without compressive failure.
  [[nodiscard]] std::size_t crushed_bar_count() const;
  [[nodiscard]] const std::vector<PrescribedMotion>& motions() const { return motions_; }
  [[nodiscard]] const std::vector<Probe>& probes() const { return probes_; }
  [[nodiscard]] const QuasiStaticSettings& settings() const { return settings_; }
  [[nodiscard]] std::size_t free_dofs() const;

 private:
  struct Impl;
  // Solves the increment to `target` from the committed state; false if not converged.
  // stop_above_fresh: return false as soon as more bars than this pass their peak strain
  // (kNoStop: iterate to convergence or max_iterations).
  static constexpr std::size_t kNoStop = static_cast<std::size_t>(-1);
  bool solve_to(double target, int& iterations, double& residual,
                std::size_t stop_above_fresh = kNoStop);
  // Bar b passes its peak strain in the current trial, for the first time (event steps).
  [[nodiscard]] bool passes_peak_in_trial(std::size_t b) const;
  // The step to `end` in event sub-steps (settings.event_bars > 0), each solved and committed.
  bool event_steps_to(double end, int& iterations, double& residual);
  void commit(double target);
  void measure();
  const Network& net_;
  QuasiStaticSettings settings_;
  std::vector<PrescribedMotion> motions_;
  std::vector<AppliedForce> forces_;
  std::vector<Probe> probes_;
  std::unique_ptr<Impl> impl_;
  int step_ = 0;
  State state_;
  EnergyLedger ledger_;
  Reading reading_;
  double initial_dissipation_ = 0.0;  // of the bars that start broken (a notch): not this run's
};

}  // namespace ldem
