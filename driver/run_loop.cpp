#include "run_loop.hpp"

#include <cstdio>
#include <stdexcept>

#include "../io/output_error.hpp"
#include "run_common.hpp"

namespace ldem {
namespace {

// A checkpoint of cases/05 (96,321 bars, about 5 MB, fsync'ed) costs some 0.01 s of CPU; one
// every tenth of a 1.2 s run added 10 % to it (measured: 1.07 -> 1.17 s user).  Runs that short
// lose little when killed, so progress checkpoints are at least this far apart in wall time.
constexpr double kLeastSecondsBetweenProgressCheckpoints = 1.0;

double seconds_since(RunClock::time_point t0) {
  return std::chrono::duration<double>(RunClock::now() - t0).count();
}

}  // namespace

RunLoop::RunLoop(const Model& model, const RunOptions& options, Stepper& stepper,
                 RunClock::time_point wall0)
    : ctx_(model, options, stepper) {
  ctx_.wall0 = wall0;
  observers_ = make_observers(ctx_);
}

void RunLoop::add_observer(std::unique_ptr<Observer> observer) {
  observers_.push_back(std::move(observer));
}

void RunLoop::start(Checkpoint* restart) {
  Stepper& stepper = ctx_.stepper;
  if (restart != nullptr) {
    ctx_.wall_before = restart->wall_seconds;
    last_snapshot_ = restart->state.step;
    last_checkpoint_step_ = restart->state.step;
    stepper.load(*restart);
    ctx_.restart = restart;
    // Results that do not match their checkpoint are a bad input, like the checkpoint itself.
    try {
      for (auto& o : observers_) o->on_start(ctx_);
    } catch (const OutputError&) {
      throw;
    } catch (const CaseError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw CaseError("--restart " + ctx_.dir.string() + ": " + e.what());
    }
    ctx_.restart = nullptr;
    // Only once the folder's results are known to continue (a refused restart changes nothing).
    detail::remove_files_of_an_earlier_run(ctx_.dir);
  } else {
    std::filesystem::remove(ctx_.dir / "checkpoint.h5");
    detail::remove_files_of_an_earlier_run(ctx_.dir);
    const RunOptions& opt = ctx_.options;
    const std::string as_run =
        detail::write_case_as_run(ctx_.dir, opt.case_text, opt.overrides, ctx_.model.spec.source,
                                  ctx_.model.spec.resolved_toml);
    if (ctx_.case_as_run_fingerprint == 0) {
      ctx_.case_as_run_fingerprint = detail::run_fingerprint(as_run, {});
    }
    for (auto& o : observers_) o->on_start(ctx_);
  }
  checkpoint_every_steps_ = std::max<std::int64_t>(1, stepper.end_step() / 10);
  last_checkpoint_ = RunClock::now();
}

void RunLoop::begin() {
  if (begun_) return;
  begun_ = true;
  if (ctx_.stepper.record_at_start()) record();
  snapshot_if_owed(true);
}

RunStatus RunLoop::advance(std::int64_t target_step) {
  if (finished_) throw std::logic_error("RunLoop::advance after finish()");
  const std::int64_t target = std::min(target_step, ctx_.stepper.end_step());
  try {
    begin();
    while (!stopped_ && ctx_.stepper.step() < target) {
      if (!step_once()) stopped_ = true;
    }
  } catch (const OutputError& e) {
    abort(Abort::output_error, e.what());
  } catch (const std::exception& e) {
    abort(Abort::internal_error, e.what());
    throw;
  }
  return ctx_.status;
}

bool RunLoop::step_once() {
  Stepper& stepper = ctx_.stepper;
  const Stepper::Advance a = stepper.advance();
  if (a.blowup) {
    ctx_.status = RunStatus::blowup;
    blowup_ = *a.blowup;
    return false;
  }
  if (a.recorded) {
    record();
    if (const auto runaway = stepper.runaway()) {
      ctx_.status = RunStatus::blowup;
      blowup_ = *runaway;
      return false;
    }
  }
  // A checkpoint is taken right after a snapshot, so a restart resumes after it.
  snapshot_if_owed(true);
  if (ctx_.options.handle_signals && detail::stop_signal() != 0) {
    ctx_.status = RunStatus::interrupted;
    return false;
  }
  for (auto& o : observers_) o->on_step(ctx_);
  return true;
}

void RunLoop::record() {
  for (auto& o : observers_) o->on_record(ctx_);
}

void RunLoop::snapshot() {
  for (auto& o : observers_) o->on_snapshot(ctx_);
  last_snapshot_ = ctx_.stepper.step();
}

void RunLoop::snapshot_if_owed(bool checkpoint_when_due) {
  const std::int64_t n = ctx_.stepper.step();
  if (!ctx_.stepper.snapshot_owed(n) || n == last_snapshot_) return;
  snapshot();
  if (!checkpoint_when_due || !ctx_.stepper.checkpoints()) return;
  const double since = seconds_since(last_checkpoint_);
  if (since >= ctx_.model.spec.output.checkpoint_wall_seconds ||
      (n - last_checkpoint_step_ >= checkpoint_every_steps_ &&
       since >= kLeastSecondsBetweenProgressCheckpoints)) {
    write_checkpoint_file();
  }
}

void RunLoop::write_checkpoint_file() {
  Checkpoint cp;
  for (auto& o : observers_) o->on_checkpoint(ctx_, cp);  // flushed, their rows counted
  ctx_.stepper.save(cp);
  cp.run_fingerprint = ctx_.run_fingerprint;
  cp.case_as_run_fingerprint = ctx_.case_as_run_fingerprint;
  cp.wall_seconds = ctx_.wall_seconds();
  write_checkpoint(ctx_.dir, cp);
  last_checkpoint_ = RunClock::now();
  last_checkpoint_step_ = ctx_.stepper.step();
}

void RunLoop::checkpoint() {
  if (finished_ || stopped_) throw std::logic_error("RunLoop::checkpoint of a stopped run");
  if (!ctx_.stepper.checkpoints()) throw std::logic_error("RunLoop::checkpoint: none kept");
  begin();
  // The restart skips the snapshot of the step it resumes at (a checkpoint follows a snapshot),
  // so write it now if this step is owed one, and not again when the run goes on.
  snapshot_if_owed(false);
  write_checkpoint_file();
}

RunStatus RunLoop::finish() {
  if (finished_) return ctx_.status;
  try {
    return finish_outputs();
  } catch (const OutputError& e) {
    abort(Abort::output_error, e.what());
    return ctx_.status;
  } catch (const std::exception& e) {
    abort(Abort::internal_error, e.what());
    throw;
  }
}

RunStatus RunLoop::finish_outputs() {
  begin();
  finished_ = true;
  Stepper& stepper = ctx_.stepper;
  RunStatus& status = ctx_.status;
  // Ended before its end step without a blow-up or a signal (a caller that steps the run
  // itself): like a stop by signal, with a checkpoint to continue from.
  if (status == RunStatus::completed && stepper.step() < stepper.end_step()) {
    status = RunStatus::interrupted;
  }
  const bool last_record_owed = stepper.finish(status);
  if (status != RunStatus::blowup) {
    if (last_record_owed) {
      record();
      snapshot();
    }
    if (status == RunStatus::interrupted && stepper.checkpoints()) {
      snapshot_if_owed(false);
      write_checkpoint_file();
    }
  }
  if (status == RunStatus::completed) {
    if (const auto why = stepper.balance_failure(ctx_.model.spec.output.max_balance_error)) {
      status = RunStatus::balance_error_exceeded;
      ctx_.summary["error"] = *why;
    }
  }
  if (status == RunStatus::blowup) ctx_.summary["error"] = blowup_;
  for (auto& o : observers_) o->on_finish(ctx_);
  return status;
}

void RunLoop::abort(Abort why, const std::string& what) {
  stopped_ = true;
  finished_ = true;
  if (why == Abort::output_error) ctx_.status = RunStatus::output_error;
  for (auto& o : observers_) o->on_abort(ctx_, why, what);
}

RunStatus output_error_at_start_up(const RunOptions& opt, bool fresh_files,
                                   const std::string& what) {
  std::fprintf(stderr, "ldem: error: %s\n", what.c_str());
  std::error_code ec;
  if (fresh_files) {
    // A fresh run's files stopped half-way through their set-up hold nothing to keep (and
    // may be what filled the disk): removed, so that the summary has room.
    for (const char* name : {"results.h5", "energy.csv", "reactions.csv"}) {
      std::filesystem::remove(opt.out_dir / name, ec);
    }
  }
  if (std::filesystem::is_directory(opt.out_dir, ec)) {
    detail::write_summary_after_output_error(opt.out_dir, nlohmann::json::object(), what);
  }
  return RunStatus::output_error;
}

}  // namespace ldem
