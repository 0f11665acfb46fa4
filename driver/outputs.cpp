// The registry of a run's outputs: one line per observer, in the order their hooks are called.
// The order matters where one output reads another: results.h5 is closed before the fracture
// analysis adds its /fracture group; the analyses fill summary.json before it is written; the
// pictures read the closed files and the summary; the closing report lists what was drawn.
// A factory returns null when its output is not asked for (--quiet, --no-plots).
#include "observer.hpp"

namespace ldem {

// Each defined in driver/outputs/<name>.cpp.
std::unique_ptr<Observer> progress_line(const RunContext&);
std::unique_ptr<Observer> results_h5(const RunContext&);
std::unique_ptr<Observer> csv_series(const RunContext&);
std::unique_ptr<Observer> fracture_tracking(const RunContext&);
std::unique_ptr<Observer> broken_bars_csv(const RunContext&);
std::unique_ptr<Observer> summary_json(const RunContext&);
std::unique_ptr<Observer> pictures(const RunContext&);
std::unique_ptr<Observer> closing_report(const RunContext&);

Observers make_observers(const RunContext& ctx) {
  using Factory = std::unique_ptr<Observer> (*)(const RunContext&);
  const Factory registry[] = {
      progress_line,      // stderr, every 2 s
      results_h5,         // results.h5 + results.xdmf
      csv_series,         // energy.csv + reactions.csv
      fracture_tracking,  // fracture.csv, /fracture, summary "fracture"
      broken_bars_csv,    // broken_bars.csv
      summary_json,       // summary.json
      pictures,           // damage.png, crack.svg, energy.png
      closing_report,     // stdout
  };
  Observers list;
  for (Factory make : registry) {
    if (auto o = make(ctx)) list.push_back(std::move(o));
  }
  return list;
}

}  // namespace ldem
