#pragma once
// The quasi-static stepper: the control increments of a QuasiStaticSolver
// (solver/quasi_static.hpp), each recorded, with step 0 recorded before the first; a snapshot
// every twentieth of the increments and at the last.  Keeps no checkpoint: --restart recomputes
// the run from the start (quasi_static_run.cpp says why).
#include <memory>

#include "../solver/quasi_static.hpp"
#include "model.hpp"
#include "stepper.hpp"

namespace ldem {

// The solver of the case (CaseError for a control or reference set the model does not have).
std::unique_ptr<QuasiStaticSolver> make_quasi_static_solver(const Model& model);

class QuasiStaticStepper final : public Stepper {
 public:
  explicit QuasiStaticStepper(const Model& model);

  Advance advance() override;
  [[nodiscard]] std::int64_t step() const override { return last_.step; }
  [[nodiscard]] std::int64_t end_step() const override { return steps_; }
  [[nodiscard]] const State& state() const override { return solver_->state(); }
  [[nodiscard]] std::vector<double> bar_damage() const override { return solver_->bar_damage(); }
  [[nodiscard]] std::size_t broken_bar_count() const override {
    return solver_->broken_bar_count();
  }
  [[nodiscard]] std::size_t crushed_bar_count() const override {
    return solver_->crushed_bar_count();
  }
  [[nodiscard]] FractureInputData fracture_input() const override {
    return ldem::fracture_input(model_, state(), bar_damage());
  }
  [[nodiscard]] const EnergyLedger& ledger() const override { return solver_->ledger(); }
  [[nodiscard]] const Reading& reading() const override { return solver_->reading(); }
  [[nodiscard]] const RunMetadata& metadata() const override { return meta_; }
  [[nodiscard]] std::vector<std::string> control_columns() const override;
  [[nodiscard]] std::vector<double> control_values() const override;
  [[nodiscard]] bool record_at_start() const override { return true; }
  [[nodiscard]] bool snapshot_owed(std::int64_t n) const override;
  bool finish(RunStatus status) override;
  [[nodiscard]] double max_relative_balance_error() const override;
  void summarise(nlohmann::json& summary, const std::string& status) const override;
  [[nodiscard]] nlohmann::json restart_advice(const std::string& status,
                                              const std::filesystem::path& dir) const override;
  [[nodiscard]] std::string progress_text(double steps_per_second) const override;
  [[nodiscard]] std::vector<std::string> closing_lines(const std::string& case_name,
                                                       const std::string& status,
                                                       double wall) const override;
  [[nodiscard]] std::string interrupted_note(const std::filesystem::path& dir) const override;

 private:
  const Model& model_;
  std::unique_ptr<QuasiStaticSolver> solver_;
  RunMetadata meta_;
  int steps_ = 1, every_snapshot_ = 1;
  QuasiStaticStep last_;  // the last increment's record (step 0 before the first)
  int unconverged_ = 0, max_iterations_ = 0;
  long total_iterations_ = 0;
  double worst_residual_ = 0.0, peak_reaction_ = 0.0;
};

}  // namespace ldem
