// The pictures (post/plot_run.py in a child process: damage.png, crack.svg, energy.png) at the
// end of a run that completed; none without output.plots or with --no-plots, none for a run
// stopped by a signal (it is asked to end now) or by a blow-up.
#include "../observer.hpp"
#include "../run_common.hpp"

namespace ldem {
namespace {

class Pictures final : public Observer {
 public:
  void on_finish(RunContext& ctx) override {
    if (ctx.status == RunStatus::blowup || ctx.status == RunStatus::interrupted) return;
    const detail::Pictures drawn = detail::draw_pictures(ctx.dir);
    if (drawn == detail::Pictures::drawn) {
      ctx.report.push_back("pictures: " + ctx.dir.string() +
                           "/{damage.png, crack.svg, energy.png}");
    } else if (drawn == detail::Pictures::interrupted) {
      ctx.status = RunStatus::interrupted;
      ctx.summary["pictures"] = "interrupted: not all drawn";
      detail::write_json_atomically(ctx.dir / "summary.json", ctx.summary);
    }
  }
};

}  // namespace

std::unique_ptr<Observer> pictures(const RunContext& ctx) {
  if (!ctx.options.plots || !ctx.model.spec.output.plots) return nullptr;
  return std::make_unique<Pictures>();
}

}  // namespace ldem
