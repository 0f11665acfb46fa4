#pragma once
// Observers: every output of a run (results.h5 + XDMF, energy.csv + reactions.csv, the fracture
// analysis, summary.json, the progress line, the pictures, the closing report) is one observer
// with named hooks, which the run loop (run_loop.hpp) calls in the order of the registry
// (outputs.cpp).  An observer reads the run through RunContext: the model, the options, the
// stepper (time, ledger, reading, state, damage) and the summary being built.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../io/checkpoint.hpp"
#include "model.hpp"
#include "run.hpp"
#include "stepper.hpp"

namespace ldem {

using RunClock = std::chrono::steady_clock;

struct RunContext {
  RunContext(const Model& m, const RunOptions& o, Stepper& s)
      : model(m), options(o), dir(o.out_dir), stepper(s) {}
  const Model& model;
  const RunOptions& options;
  std::filesystem::path dir;
  Stepper& stepper;
  // A restart: the checkpoint the run continues from (during on_start only; its state already
  // loaded into the stepper).  Null for a fresh run and for a recomputed quasi-static one.
  const Checkpoint* restart = nullptr;
  // The run's identity (io/checkpoint.hpp): its case text and overrides, and DIR/case.toml.
  std::uint64_t run_fingerprint = 0, case_as_run_fingerprint = 0;
  RunStatus status = RunStatus::completed;
  // summary.json as it is being built: observers add their parts (the fracture analysis, the
  // pictures) before the summary observer writes it.
  nlohmann::json summary = nlohmann::json::object();
  // Lines for the end of the closing report on stdout (the pictures drawn).
  std::vector<std::string> report;
  RunClock::time_point wall0 = RunClock::now();
  double wall_before = 0.0;  // wall time of the run's earlier parts (restarts)
  [[nodiscard]] double wall_seconds() const {
    return wall_before + std::chrono::duration<double>(RunClock::now() - wall0).count();
  }
};

// Why a run stops without finishing: an output could not be written (exit code 6, what was
// written left consistent), or an exception inside the run (a bug, exit code 1).
enum class Abort { output_error, internal_error };

class Observer {
 public:
  virtual ~Observer() = default;
  // The outputs open (created; reopened and cut back to ctx.restart for a restart).
  virtual void on_start(RunContext& ctx) { (void)ctx; }
  // A record is due: the stepper's ledger and reading are those to record.
  virtual void on_record(RunContext& ctx) { (void)ctx; }
  // A snapshot of the stepper's state is due; what is written must be on disk afterwards (the
  // files flushed together, so that a killed run leaves them at the same row).
  virtual void on_snapshot(RunContext& ctx) { (void)ctx; }
  // A checkpoint is being written: flush and give the rows written so far.
  virtual void on_checkpoint(RunContext& ctx, Checkpoint& cp) {
    (void)ctx;
    (void)cp;
  }
  // After every step or increment.
  virtual void on_step(RunContext& ctx) { (void)ctx; }
  // The run ended with ctx.status (an observer may change it: pictures stopped by a signal).
  virtual void on_finish(RunContext& ctx) { (void)ctx; }
  // The run stopped on an error: close what can be closed, never throw.
  virtual void on_abort(RunContext& ctx, Abort why, const std::string& what) {
    (void)ctx;
    (void)why;
    (void)what;
  }
};

using Observers = std::vector<std::unique_ptr<Observer>>;

// The registry (outputs.cpp): every output of a run, in the order their hooks are called.
Observers make_observers(const RunContext& ctx);

}  // namespace ldem
