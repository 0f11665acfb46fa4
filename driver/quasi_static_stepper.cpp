#include "quasi_static_stepper.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace ldem {
namespace {

// What summary.json says of continuing an interrupted quasi-static run.
constexpr const char* kRecomputeNote =
    "--restart DIR recomputes the run from the start into DIR, with the bits of an uninterrupted "
    "run (a quasi-static run keeps no checkpoint)";

}  // namespace

std::unique_ptr<QuasiStaticSolver> make_quasi_static_solver(const Model& model) {
  const CaseSpec& spec = model.spec;
  const QuasiStaticSpec& q = spec.quasi_static;
  auto lookup = [&](const std::string& name, const char* key) {
    auto it = model.node_sets.find(name);
    if (it == model.node_sets.end() || it->second.empty()) {
      std::string known;
      for (const auto& [n, _] : model.node_sets) known += (known.empty() ? "" : ", ") + n;
      throw CaseError(
          fmt::format("{}: quasi_static.{} = \"{}\" is not a node set of this model "
                      "with nodes (known: {})",
                      spec.source, key, name, known));
    }
    return it->second;
  };
  QuasiStaticSettings s;
  s.steps = q.steps;
  s.max_iterations = q.max_iterations;
  s.tolerance = q.tolerance;
  s.event_bars = q.event_bars;
  s.control_nodes = lookup(q.control_nodes, "control_nodes");
  if (!q.control_reference.empty()) {
    s.control_reference = lookup(q.control_reference, "control_reference");
  }
  s.control_component = q.control_component;
  s.final_control = q.final_control;
  s.fixed_component = spec.solver.fixed_component;
  try {
    return std::make_unique<QuasiStaticSolver>(model.network(), s, model.motions, model.forces,
                                               model.probes);
  } catch (const std::exception& e) {
    throw CaseError(fmt::format("{}: {}", spec.source, e.what()));
  }
}

QuasiStaticStepper::QuasiStaticStepper(const Model& model)
    : model_(model), solver_(make_quasi_static_solver(model)) {
  const CaseSpec& spec = model.spec;
  meta_.case_name = spec.name;
  meta_.spacing = model.network().spacing;
  meta_.time_step = 1.0 / spec.quasi_static.steps;  // pseudo-time per step
  meta_.critical_time_step = 0.0;
  for (const auto& m : model.motions) meta_.motion_names.push_back(m.name);
  for (const auto& p : model.probes) meta_.probe_names.push_back(p.name);
  steps_ = spec.quasi_static.steps;
  every_snapshot_ = std::max(1, steps_ / 20);
}

Stepper::Advance QuasiStaticStepper::advance() {
  last_ = solver_->advance();
  if (!last_.converged) ++unconverged_;
  max_iterations_ = std::max(max_iterations_, last_.iterations);
  total_iterations_ += last_.iterations;
  worst_residual_ = std::max(worst_residual_, last_.residual);
  for (double r : solver_->reading().reaction)
    peak_reaction_ = std::max(peak_reaction_, std::abs(r));
  return Advance{true, std::nullopt};
}

// reactions.csv: the step's control record, then the columns of an explicit run's reactions
// (without its time column).
std::vector<std::string> QuasiStaticStepper::control_columns() const {
  return {"step", "load_factor", "control", "iterations", "residual"};
}
std::vector<double> QuasiStaticStepper::control_values() const {
  return {static_cast<double>(last_.step), last_.load_factor, last_.control,
          static_cast<double>(last_.iterations), last_.residual};
}

bool QuasiStaticStepper::snapshot_owed(std::int64_t n) const {
  return n % every_snapshot_ == 0 || n == steps_;
}

bool QuasiStaticStepper::finish(RunStatus status) {
  (void)status;
  return false;  // the last increment was recorded and snapshotted in the loop
}

// The check of a quasi-static ledger, which closes by construction (fracture = W − U): W − U
// against Σ law dissipation.
double QuasiStaticStepper::max_relative_balance_error() const {
  const EnergyLedger& e = solver_->ledger();
  return e.max_external_work > 0.0 ? std::abs(e.fracture - e.fracture_law) / e.max_external_work
                                   : 0.0;
}

void QuasiStaticStepper::summarise(nlohmann::json& summary, const std::string& status) const {
  const EnergyLedger& e = solver_->ledger();
  summary["solver"] = "quasi_static";
  if (status == "interrupted") summary["steps_asked"] = steps_;
  summary["time_note"] = "quasi-static: time is the pseudo-time control/final_control";
  summary["quasi_static"] = {{"steps", steps_},
                             {"free_dofs", solver_->free_dofs()},
                             {"unconverged_steps", unconverged_},
                             {"max_iterations_in_a_step", max_iterations_},
                             {"total_iterations", total_iterations_},
                             {"worst_residual", worst_residual_},
                             {"tolerance", model_.spec.quasi_static.tolerance},
                             {"peak_reaction", peak_reaction_}};
  // What displacement control could not follow: the energy released where the load drops within
  // a step (a local snap-back), dissipated dynamically in a real test.
  summary["energy"]["snap_through_loss"] = e.fracture - e.fracture_law;
  summary["energy"]["note"] =
      "quasi-static: fracture = W - U; max_relative_balance_error = |fracture - fracture_law| / "
      "max W (trapezoidal work against the law's dissipation)";
}

nlohmann::json QuasiStaticStepper::restart_advice(const std::string& status,
                                                  const std::filesystem::path& dir) const {
  (void)dir;
  if (status == "interrupted" || status == "output_error" || status == "internal_error") {
    return kRecomputeNote;
  }
  return nullptr;
}

std::string QuasiStaticStepper::progress_text(double steps_per_second) const {
  (void)steps_per_second;
  return fmt::format("[ldem] step {}/{}  control {:.4g} m  load factor {:.4g}  broken {}",
                     last_.step, steps_, last_.control, last_.load_factor,
                     solver_->broken_bar_count());
}

std::vector<std::string> QuasiStaticStepper::closing_lines(const std::string& case_name,
                                                           const std::string& status,
                                                           double wall) const {
  return {fmt::format(
      "{}: {} in {:.1f} s, {} quasi-static steps ({} secant iterations, {} unconverged), {} "
      "broken bars, fracture W-U vs law {:.3g}% of max external work",
      case_name, status, wall, steps_, total_iterations_, unconverged_, solver_->broken_bar_count(),
      100.0 * max_relative_balance_error())};
}

std::string QuasiStaticStepper::interrupted_note(const std::filesystem::path& dir) const {
  return fmt::format(
      "ldem: interrupted at quasi-static step {} of {}; the results up to it are in {} (--restart "
      "DIR recomputes the run from the start, with the same bits)",
      last_.step, steps_, dir.string());
}

}  // namespace ldem
