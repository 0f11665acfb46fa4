// The progress line on stderr (--quiet: none), every 2 s of wall time: rewritten in place on a
// terminal, one line each otherwise.
#include <unistd.h>

#include <cstdio>

#include "../observer.hpp"

namespace ldem {
namespace {

class ProgressLine final : public Observer {
 public:
  void on_start(RunContext& ctx) override {
    tty_ = isatty(STDERR_FILENO) != 0;
    last_ = RunClock::now();
    first_step_ = ctx.stepper.step();
  }
  void on_step(RunContext& ctx) override {
    if (std::chrono::duration<double>(RunClock::now() - last_).count() < 2.0) return;
    last_ = RunClock::now();
    const double wall = std::chrono::duration<double>(RunClock::now() - ctx.wall0).count();
    const double rate =
        static_cast<double>(ctx.stepper.step() - first_step_) / std::max(wall, 1e-9);
    std::fprintf(stderr, "%s%s%s", tty_ ? "\r" : "", ctx.stepper.progress_text(rate).c_str(),
                 tty_ ? "   " : "\n");
    std::fflush(stderr);
  }
  void on_finish(RunContext& ctx) override {
    (void)ctx;
    if (tty_) std::fprintf(stderr, "\n");
  }
  void on_abort(RunContext& ctx, Abort why, const std::string& what) override {
    (void)ctx;
    (void)what;
    if (why == Abort::output_error && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool tty_ = false;
  RunClock::time_point last_;
  std::int64_t first_step_ = 0;
};

}  // namespace

std::unique_ptr<Observer> progress_line(const RunContext& ctx) {
  if (!ctx.options.progress) return nullptr;
  return std::make_unique<ProgressLine>();
}

}  // namespace ldem
