#pragma once
// The one run loop: drives a stepper (explicit or quasi-static, stepper.hpp) and the observers of
// the registry (observer.hpp, outputs.cpp) through start, the steps, checkpoints and the end, and
// turns what happens into the run's status (exit codes: run.hpp, docs/results_format.md).
//
//   start     outputs opened (observers' on_start), the identity of the run kept
//   begin     the record and snapshot the stepper owes before its first step
//   each step advance; on_record when recorded (a runaway after it is a blow-up); on_snapshot when
//             the new step is owed one, then a checkpoint when due (explicit); a stop signal ends
//             the loop (interrupted); on_step
//   finish    the last record and snapshot (completed), a checkpoint to continue from
//             (interrupted), the balance check (exit 5), then on_finish in the registry's order
//   abort     an OutputError (exit 6) or any other exception (exit 1): on_abort, files left
//             consistent, the summary saying so
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "observer.hpp"

namespace ldem {

class RunLoop {
 public:
  // The output folder (ctx.dir = options.out_dir) is checked and locked by the caller.
  RunLoop(const Model& model, const RunOptions& options, Stepper& stepper,
          RunClock::time_point wall0);
  RunLoop(const RunLoop&) = delete;
  RunLoop& operator=(const RunLoop&) = delete;

  [[nodiscard]] RunContext& context() { return ctx_; }
  [[nodiscard]] const RunContext& context() const { return ctx_; }
  // Adds an observer after those of the registry (the Python module's record callback).
  void add_observer(std::unique_ptr<Observer> observer);

  // Opens the outputs.  `restart`: the checkpoint to continue from (its state is moved into the
  // stepper; results that do not match it are a bad input, CaseError).  Without one, a fresh
  // start: the files of an earlier run removed, DIR/case.toml written and, unless
  // ctx.case_as_run_fingerprint is already set (a recomputed quasi-static run keeps the identity
  // of the one it continues), its fingerprint taken.  Throws what set-up throws (OutputError
  // included: see output_error_at_start_up).
  void start(Checkpoint* restart);

  // Steps until the step count reaches `target` (at most end_step()), a blow-up or a stop signal;
  // returns the status (completed while the run can go on).
  RunStatus advance(std::int64_t target);
  // A checkpoint of the current step, its owed snapshot written first (a restart skips it).
  void checkpoint();
  // Ends the run once; later calls return the status.
  RunStatus finish();

  [[nodiscard]] RunStatus status() const { return ctx_.status; }
  [[nodiscard]] bool stopped() const { return stopped_; }
  [[nodiscard]] bool finished() const { return finished_; }

 private:
  void begin();
  bool step_once();  // false when the run stopped (blow-up, signal)
  void record();
  void snapshot();
  void snapshot_if_owed(bool checkpoint_when_due);
  void write_checkpoint_file();
  RunStatus finish_outputs();
  void abort(Abort why, const std::string& what);

  RunContext ctx_;
  Observers observers_;
  bool begun_ = false, stopped_ = false, finished_ = false;
  std::string blowup_;
  // The step whose snapshot is written (a restart's first step: a checkpoint follows a
  // snapshot); -1: none.
  std::int64_t last_snapshot_ = -1;
  // Checkpoints: every output.checkpoint_wall_seconds of wall time, and every tenth of the run's
  // steps (at least kLeastSecondsBetweenProgressCheckpoints apart), at a snapshot.
  RunClock::time_point last_checkpoint_ = RunClock::now();
  std::int64_t last_checkpoint_step_ = 0, checkpoint_every_steps_ = 1;
};

// An OutputError while the outputs were being set up (read-only or full folder): nothing of the
// run is in DIR.  Files a fresh set-up left half-made are removed (they may be what filled the
// disk), the summary says why; returns RunStatus::output_error.
RunStatus output_error_at_start_up(const RunOptions& options, bool fresh_files,
                                   const std::string& what);

}  // namespace ldem
