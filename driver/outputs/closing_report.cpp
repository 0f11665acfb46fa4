// The closing lines on stdout (RunOptions::report): what the run did, where its results are, and
// the lines other observers added (ctx.report: the pictures drawn).  None after a blow-up, whose
// message is on stderr.
#include <cstdio>

#include "../observer.hpp"

namespace ldem {
namespace {

class ClosingReport final : public Observer {
 public:
  void on_finish(RunContext& ctx) override {
    if (ctx.status == RunStatus::blowup) return;
    const double wall = ctx.summary.value("wall_seconds", ctx.wall_seconds());
    for (const std::string& line :
         ctx.stepper.closing_lines(ctx.model.spec.name, status_name(ctx.status), wall)) {
      std::printf("%s\n", line.c_str());
    }
    std::printf("results: %s/{results.h5, results.xdmf, energy.csv, reactions.csv, summary.json}\n",
                ctx.dir.string().c_str());
    for (const std::string& line : ctx.report) std::printf("%s\n", line.c_str());
  }
};

}  // namespace

std::unique_ptr<Observer> closing_report(const RunContext& ctx) {
  if (!ctx.options.report) return nullptr;
  return std::make_unique<ClosingReport>();
}

}  // namespace ldem
