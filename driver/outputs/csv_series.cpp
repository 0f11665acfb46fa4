// DIR/energy.csv and DIR/reactions.csv (io/csv_writer.hpp): one row per record, flushed with
// results.h5 at every snapshot so that a killed run leaves them at the same row.
#include "../../io/csv_writer.hpp"
#include "../observer.hpp"

namespace ldem {
namespace {

class CsvSeriesPair final : public Observer {
 public:
  void on_start(RunContext& ctx) override {
    const Stepper& s = ctx.stepper;
    if (ctx.restart != nullptr) {
      energy_ = CsvSeries::reopen(ctx.dir / "energy.csv", energy_series_columns(s),
                                  ctx.restart->csv_energy_rows);
      reactions_ = CsvSeries::reopen(ctx.dir / "reactions.csv", reaction_series_columns(s),
                                     ctx.restart->csv_reading_rows);
    } else {
      energy_ = CsvSeries::create(ctx.dir / "energy.csv", energy_series_columns(s));
      reactions_ = CsvSeries::create(ctx.dir / "reactions.csv", reaction_series_columns(s));
    }
  }
  void on_record(RunContext& ctx) override {
    energy_.append(energy_series_row(ctx.stepper));
    reactions_.append(reaction_series_row(ctx.stepper));
  }
  void on_snapshot(RunContext& ctx) override {
    (void)ctx;
    energy_.flush();
    reactions_.flush();
  }
  void on_checkpoint(RunContext& ctx, Checkpoint& cp) override {
    on_snapshot(ctx);
    cp.csv_energy_rows = energy_.rows();
    cp.csv_reading_rows = reactions_.rows();
  }
  void on_finish(RunContext& ctx) override {
    (void)ctx;
    energy_.close();
    reactions_.close();
  }
  void on_abort(RunContext& ctx, Abort why, const std::string& what) override {
    (void)ctx;
    (void)what;
    // The files end at a whole row (csv_writer.hpp) whatever fails here.
    for (CsvSeries* csv : {&energy_, &reactions_}) {
      try {
        if (why == Abort::output_error) {
          csv->close();
        } else {
          csv->flush();
        }
      } catch (const std::exception&) {
      }
    }
  }

 private:
  CsvSeries energy_, reactions_;
};

}  // namespace

std::unique_ptr<Observer> csv_series(const RunContext& ctx) {
  (void)ctx;
  return std::make_unique<CsvSeriesPair>();
}

}  // namespace ldem
