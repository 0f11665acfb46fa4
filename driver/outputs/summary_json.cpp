// DIR/summary.json (docs/results_format.md): "running" from the start, the status and the run's
// figures at the end, what went wrong after an error (run_common.hpp,
// write_summary_after_output_error), and the stderr lines that go with a failed status.
#include <cstdio>

#include "../observer.hpp"
#include "../run_common.hpp"

namespace ldem {
namespace {

class SummaryJson final : public Observer {
 public:
  void on_start(RunContext& ctx) override {
    fill(ctx, "running", EnergyLedger{}, 0.0);
    detail::write_json_atomically(ctx.dir / "summary.json", ctx.summary);
  }
  void on_finish(RunContext& ctx) override {
    fill(ctx, status_name(ctx.status), ctx.stepper.ledger(), ctx.wall_seconds());
    detail::write_json_atomically(ctx.dir / "summary.json", ctx.summary);
    if (ctx.status == RunStatus::blowup) {
      std::fprintf(stderr, "ldem: %s\nldem: results up to the last good output are in %s\n",
                   ctx.summary["error"].get<std::string>().c_str(), ctx.dir.string().c_str());
    } else if (ctx.status == RunStatus::balance_error_exceeded) {
      std::fprintf(stderr, "ldem: error: %s\n", ctx.summary["error"].get<std::string>().c_str());
    } else if (ctx.status == RunStatus::interrupted) {
      const std::string note = ctx.stepper.interrupted_note(ctx.dir);
      if (!note.empty()) std::fprintf(stderr, "%s\n", note.c_str());
    }
  }
  void on_abort(RunContext& ctx, Abort why, const std::string& what) override {
    if (why == Abort::output_error) {
      std::fprintf(stderr, "ldem: error: %s\n", what.c_str());
      try {
        fill(ctx, "output_error", ctx.stepper.ledger(), ctx.wall_seconds());
      } catch (const std::exception&) {
      }
      detail::write_summary_after_output_error(ctx.dir, ctx.summary, what);
      const bool resumable =
          ctx.stepper.checkpoints() && std::filesystem::exists(ctx.dir / "checkpoint.h5");
      std::fprintf(stderr,
                   "ldem: the run stopped at step %lld: its output could not be written; what was "
                   "written before is in %s%s\n",
                   static_cast<long long>(ctx.stepper.step()), ctx.dir.string().c_str(),
                   resumable ? " (--restart continues from its last checkpoint)" : "");
      return;
    }
    // Any other exception (a bug, exit code 1): the summary says "internal_error", not "running".
    try {
      fill(ctx, "internal_error", ctx.stepper.ledger(), ctx.wall_seconds());
      ctx.summary["error"] = what;
      detail::write_json_atomically(ctx.dir / "summary.json", ctx.summary);
    } catch (const std::exception&) {
      std::fprintf(stderr, "ldem: error: %s could not be written\n",
                   (ctx.dir / "summary.json").string().c_str());
    }
  }

 private:
  static void fill(RunContext& ctx, const std::string& status, const EnergyLedger& e, double wall) {
    const Model& model = ctx.model;
    const Stepper& stepper = ctx.stepper;
    nlohmann::json& s = ctx.summary;
    s.update(detail::model_summary(model));
    s["status"] = status;
    s["steps"] = stepper.step();
    s["time"] = stepper.time();
    s["wall_seconds"] = wall;
    s["broken_bars"] = stepper.broken_bar_count();
    if (model.network().bars.crushable()) s["crushed_bars"] = stepper.crushed_bar_count();
    s["overrides"] = ctx.options.overrides;
    s["energy"] = detail::energy_summary(e, stepper.max_relative_balance_error());
    if (model.grains) s["texture"] = detail::grain_summary(model, stepper.state());
    // Without a checkpoint the summary holds the run's identity (a quasi-static --restart
    // checks it).
    if (!stepper.checkpoints()) {
      s["run_fingerprint"] = ctx.run_fingerprint;
      s["case_as_run_fingerprint"] = ctx.case_as_run_fingerprint;
    }
    stepper.summarise(s, status);
    const nlohmann::json advice = stepper.restart_advice(status, ctx.dir);
    if (!advice.is_null()) s["restart"] = advice;
  }
};

}  // namespace

std::unique_ptr<Observer> summary_json(const RunContext& ctx) {
  (void)ctx;
  return std::make_unique<SummaryJson>();
}

}  // namespace ldem
