// DIR/results.h5 and DIR/results.xdmf (io/results_writer.hpp): every record's ledger and reading,
// every snapshot's state and damage, the final per-bar state.
#include <optional>

#include "../observer.hpp"

namespace ldem {
namespace {

class ResultsH5 final : public Observer {
 public:
  void on_start(RunContext& ctx) override {
    const Network& net = ctx.model.network();
    if (ctx.restart != nullptr) {
      writer_.emplace(
          ResultsWriter::reopen(ctx.dir, net, ctx.stepper.metadata(), ctx.restart->counts));
    } else {
      writer_.emplace(ctx.dir, net, ctx.stepper.metadata());
    }
  }
  void on_record(RunContext& ctx) override {
    writer_->write_energy(ctx.stepper.ledger());
    writer_->write_reading(ctx.stepper.reading());
  }
  void on_snapshot(RunContext& ctx) override {
    // Flushes results.h5 and rewrites results.xdmf (results_writer.hpp).
    const std::vector<double> stress = ctx.stepper.snapshot_stress();
    writer_->write_snapshot(ctx.stepper.state(), ctx.model.network(), ctx.stepper.bar_damage(),
                            stress);
  }
  void on_checkpoint(RunContext& ctx, Checkpoint& cp) override {
    (void)ctx;
    writer_->flush();
    cp.counts = writer_->counts();
  }
  void on_finish(RunContext& ctx) override {
    if (ctx.status != RunStatus::blowup) {
      writer_->write_final_state(ctx.stepper.state());
      writer_->write_xdmf();
    }
    writer_->close();
  }
  void on_abort(RunContext& ctx, Abort why, const std::string& what) override {
    (void)ctx;
    (void)what;
    if (!writer_) return;
    // Closed as far as it goes: results.h5 keeps what its last flush wrote; the last checkpoint
    // (if any) still continues the run (--restart).
    try {
      if (why == Abort::output_error) {
        writer_->close();
      } else {
        writer_->flush();
      }
    } catch (const std::exception&) {
    }
  }

 private:
  std::optional<ResultsWriter> writer_;
};

}  // namespace

std::unique_ptr<Observer> results_h5(const RunContext& ctx) {
  (void)ctx;
  return std::make_unique<ResultsH5>();
}

}  // namespace ldem
