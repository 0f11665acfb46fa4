#include "quasi_static_run.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "../io/output_error.hpp"
#include "quasi_static_stepper.hpp"
#include "run_common.hpp"
#include "run_loop.hpp"

namespace ldem {
namespace {

// A quasi-static run keeps no checkpoint: its increments reuse one factorisation of the stiffness,
// modified by rank-k updates as bars soften, so a state read back and refactorised would not
// continue with the same bits. The run is deterministic and short, so --restart recomputes it from
// the start into the same folder. What is checked is what an explicit restart checks: DIR holds a
// quasi-static run that did not complete, of the same case (its own text and overrides, or
// DIR/case.toml without any). Returns DIR/summary.json.
nlohmann::json restartable_run(const CaseSpec& spec, const RunOptions& opt) {
  const std::filesystem::path file = opt.out_dir / "summary.json";
  const auto refuse = [&](const std::string& why) {
    return CaseError(fmt::format("{}: --restart {}: {}", spec.source, opt.out_dir.string(), why));
  };
  std::ifstream in(file);
  if (!in) throw refuse("there is no run to continue (no " + file.string() + ")");
  nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  if (s.is_discarded() || !s.is_object()) throw refuse(file.string() + " is not a run's summary");
  if (s.value("solver", "") != "quasi_static") {
    throw refuse("the run there is not a quasi-static run of this case");
  }
  if (s.value("status", "") == "completed") throw refuse("the run there is complete");
  const std::uint64_t id = detail::run_fingerprint(opt.case_text, opt.overrides);
  const auto same = [&](const char* key) {
    return s.contains(key) && s[key].is_number_unsigned() && s[key].get<std::uint64_t>() == id;
  };
  if (!same("run_fingerprint") && !same("case_as_run_fingerprint")) {
    throw refuse("the run there belongs to another case or other --set overrides");
  }
  return s;
}

}  // namespace

std::string describe_quasi_static_case(const CaseSpec& spec) {
  const Model model = build_model(spec);
  const auto solver = make_quasi_static_solver(model);
  const Network& net = model.network();
  const QuasiStaticSpec& q = spec.quasi_static;
  std::string out;
  out += fmt::format("case            {} ({})\n", spec.name, spec.source);
  out += fmt::format("modules         {} x {} x {} ({} kept), Lc = {:g} m\n",
                     spec.lattice.modules[0], spec.lattice.modules[1], spec.lattice.modules[2],
                     model.lattice.modules, spec.lattice.spacing);
  out += fmt::format("nodes           {}\n", net.nodes.size());
  out += fmt::format("bars            {} ({} start broken)\n", net.bars.size(),
                     model.lattice.notched_bars);
  out += fmt::format("mass            {:.6g} kg\n", model.total_mass());
  out += fmt::format("solver          quasi-static secant iteration, {} free DOFs\n",
                     solver->free_dofs());
  out += fmt::format("control         {}{} along {}: 0 to {:g} m in {} steps\n", q.control_nodes,
                     q.control_reference.empty() ? "" : " - " + q.control_reference,
                     "xyz"[q.control_component], q.final_control, q.steps);
  out += fmt::format("boundary        {} prescribed motion(s), {} applied force(s), {} probe(s)\n",
                     model.motions.size(), model.forces.size(), model.probes.size());
  return out;
}

RunStatus run_quasi_static(const CaseSpec& spec, const RunOptions& opt) {
  const RunClock::time_point wall0 = RunClock::now();
  // The identity of the run to continue (its case and overrides, or DIR/case.toml), checked before
  // anything in the folder changes.
  nlohmann::json earlier;
  if (opt.restart) earlier = restartable_run(spec, opt);
  const Model model = build_model(spec);
  QuasiStaticStepper stepper(model);
  if (opt.handle_signals && detail::stop_signal() != 0) {
    std::fprintf(stderr, "ldem: interrupted during start-up; nothing was written to %s\n",
                 opt.out_dir.string().c_str());
    return RunStatus::interrupted;
  }
  std::optional<detail::OutputLock> lock;
  try {
    detail::prepare_output_dir(opt.out_dir);
    detail::check_case_file_kept(opt.out_dir, spec.source, opt.overrides);
    lock.emplace(opt.out_dir);
  } catch (const OutputError& e) {
    std::fprintf(stderr, "ldem: error: %s\n", e.what());
    return RunStatus::output_error;
  }
  RunLoop loop(model, opt, stepper, wall0);
  RunContext& ctx = loop.context();
  if (opt.restart) {
    // The recomputed run keeps the identity of the one it continues, so that either form of the
    // case can restart it again.
    ctx.run_fingerprint = earlier["run_fingerprint"].get<std::uint64_t>();
    ctx.case_as_run_fingerprint = earlier.value("case_as_run_fingerprint", std::uint64_t{0});
    ctx.summary["restarted"] = "recomputed from the start: a quasi-static run keeps no checkpoint";
  } else {
    ctx.run_fingerprint = detail::run_fingerprint(opt.case_text, opt.overrides);
  }
  try {
    loop.start(nullptr);  // fresh files: the run is recomputed from its start
  } catch (const OutputError& e) {
    return output_error_at_start_up(opt, true, e.what());
  }
  loop.advance(stepper.end_step());
  return loop.finish();
}

}  // namespace ldem
