#include "run.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>

#include "../io/checkpoint.hpp"
#include "../io/csv_writer.hpp"
#include "../io/output_error.hpp"
#include "../io/results_writer.hpp"
#include "fracture_observer.hpp"
#include "quasi_static_run.hpp"
#include "run_common.hpp"

namespace ldem {
namespace {

// A checkpoint of cases/05 (96,321 bars, about 5 MB, fsync'ed) costs some 0.01 s of CPU; one
// every tenth of a 1.2 s run added 10 % to it (measured: 1.07 -> 1.17 s user).  Runs that short
// lose little when killed, so progress checkpoints are at least this far apart in wall time.
constexpr double kLeastSecondsBetweenProgressCheckpoints = 1.0;

// SIGINT/SIGTERM during start-up (the model's construction), before the output folder is
// touched: the run ends with exit code 3 and nothing written.
struct InterruptedAtStartUp {};

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::uint64_t fingerprint(const std::string& text, const std::vector<std::string>& overrides) {
  return detail::run_fingerprint(text, overrides);
}

// Steps between records of an interval [s] (0: `count` records per run).  An interval as long as
// the run or longer is the run's length (only the first step and the end are recorded); it is
// clamped before the conversion, since llround of a ratio past 2^63 (1e300 / dt) is undefined and
// gave 1, a record every step.
std::int64_t steps_for(double interval, double dt, std::int64_t total, std::int64_t count) {
  if (interval > 0.0) {
    const double ratio = interval / dt;
    if (!(ratio < static_cast<double>(total))) return std::max<std::int64_t>(1, total);
    return std::max<std::int64_t>(1, std::llround(ratio));
  }
  return std::max<std::int64_t>(1, total / count);
}

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::completed:
      return "completed";
    case RunStatus::interrupted:
      return "interrupted";
    case RunStatus::blowup:
      return "blowup";
    case RunStatus::balance_error_exceeded:
      return "balance_error_exceeded";
    case RunStatus::output_error:
      return "output_error";
  }
  return "unknown";
}

std::string python() {
  return access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
}

}  // namespace

namespace detail {

nlohmann::json model_summary(const Model& model) {
  const CaseSpec& spec = model.spec;
  const Network& net = model.network();
  nlohmann::json j;
  j["case"] = spec.name;
  j["source"] = spec.source;
  j["ldem_version"] = LDEM_VERSION;
  j["nodes"] = net.nodes.size();
  j["bars"] = net.bars.size();
  j["bars_by_kind"] = {{"edge", model.lattice.bars_by_kind[0]},
                       {"centre", model.lattice.bars_by_kind[1]},
                       {"diagonal", model.lattice.bars_by_kind[2]},
                       {"mirror", model.lattice.mirror_bars}};
  j["modules"] = model.lattice.modules;
  j["notched_bars"] = model.lattice.notched_bars;
  j["mass"] = model.total_mass();
  if (model.particles) {
    const ParticleModel& pm = *model.particles;
    const double n = static_cast<double>(pm.radius.size());
    j["front_end"] = "particles";
    j["particles"] = {
        {"dimension", pm.dimension},
        {"count", pm.radius.size()},
        {"bonds", net.bars.size()},
        {"unbonded", pm.unbonded_particles},
        // Mean coordination number: bonds per particle, counted at both ends.
        {"coordination", n > 0 ? 2.0 * static_cast<double>(net.bars.size()) / n : 0.0},
        // Of a generated packing in its region (null when the packing came from a file).
        {"solid_fraction",
         model.solid_fraction > 0.0 ? nlohmann::json(model.solid_fraction) : nlohmann::json()},
        {"porosity", model.solid_fraction > 0.0 ? nlohmann::json(1.0 - model.solid_fraction)
                                                : nlohmann::json()},
        {"walls", model.rotational.walls.size()}};
    if (pm.bonds_not_created > 0 || model.spec.particles.crack_count > 0) {
      j["particles"]["bonds_not_created_by_cracks"] = pm.bonds_not_created;
    }
    if (model.rotational.impactor) {
      const std::size_t s = net.nodes.size() - 1;
      j["impactor"] = {{"name", model.rotational.impactor->name},
                       {"node", s},
                       {"mass", net.nodes.mass[s]},
                       {"radius", pm.radius[s]}};
    }
  }
  return j;
}

// [particles.grains]: bonds and broken bonds by phase (strong grain interior, interface of two
// strong grains, weak phase): the liberation question of Oladele, Bbosa & Weatherley (2021).
nlohmann::json grain_summary(const Model& model, const State& st) {
  const Network& net = model.network();
  const GrainTexture& g = *model.grains;
  std::size_t bonds[3] = {0, 0, 0}, broken[3] = {0, 0, 0}, weak_particles = 0;
  for (std::size_t b = 0; b < net.bars.size(); ++b) {
    const int ph = static_cast<int>(g.phase(net.bars.node_a[b], net.bars.node_b[b]));
    ++bonds[ph];
    broken[ph] += st.max_strain[b] >= net.bars.ultimate_strain[b] ? 1 : 0;
  }
  std::size_t weak_grains = 0;
  for (std::uint8_t w : g.weak) weak_grains += w;
  for (std::uint32_t gr : g.grain) weak_particles += g.weak[gr];
  return {{"grains", g.weak.size()},
          {"weak_grains", weak_grains},
          {"weak_particles", weak_particles},
          {"bonds", {{"strong", bonds[0]}, {"interface", bonds[1]}, {"weak", bonds[2]}}},
          {"broken", {{"strong", broken[0]}, {"interface", broken[1]}, {"weak", broken[2]}}}};
}

nlohmann::json energy_summary(const EnergyLedger& e, double max_relative_balance_error) {
  return {{"time", e.time},
          {"external_work", e.external_work},
          {"kinetic", e.kinetic},
          {"elastic", e.elastic},
          {"damping", e.damping},
          {"fracture", e.fracture},
          {"fracture_law", e.fracture_law},
          {"balance_error", e.balance_error()},
          {"max_relative_balance_error", max_relative_balance_error}};
}

void write_json_atomically(const std::filesystem::path& file, const nlohmann::json& j) {
  const auto tmp = std::filesystem::path(file.string() + ".tmp");
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << j.dump(2) << "\n";
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw OutputError("cannot write " + tmp.string() + ": " + std::strerror(errno));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw OutputError("cannot rename " + tmp.string() + ": " + ec.message());
}

std::string write_case_as_run(const std::filesystem::path& dir, const std::string& case_text,
                              const std::vector<std::string>& overrides, const std::string& source,
                              const std::string& resolved_toml) {
  std::string text;
  if (overrides.empty() || resolved_toml.empty()) {
    text = case_text;
  } else {
    text = "# The case as run: " + source + " with\n";
    for (std::string o : overrides) {
      std::replace(o.begin(), o.end(), '\n', ' ');
      text += "#   --set " + o + "\n";
    }
    text +=
        "# resolved (comments of the file dropped; docs/case_reference.md, \"--set "
        "overrides\")\n";
    text += resolved_toml;
  }
  std::ofstream out(dir / "case.toml", std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw OutputError("cannot write " + (dir / "case.toml").string());
  return text;
}

Pictures draw_pictures(const std::filesystem::path& dir) {
  return draw_pictures_in_child(dir, python());
}

}  // namespace detail

std::string describe_case(const CaseSpec& spec, int threads) {
  if (spec.method == SolverMethod::quasi_static) return describe_quasi_static_case(spec);
  const Model model = build_model(spec);
  const auto sim = make_simulation(model, threads);
  const Network& net = model.network();
  const auto& k = model.lattice.bars_by_kind;
  const double steps = std::ceil(spec.solver.end_time / sim->dt());
  std::string out;
  out += fmt::format("case            {} ({})\n", spec.name, spec.source);
  if (model.particles) {
    const ParticleModel& pm = *model.particles;
    out += fmt::format("particles       {} ({}D), {} unbonded, solid fraction {:.4f}\n",
                       pm.radius.size(), pm.dimension, pm.unbonded_particles, model.solid_fraction);
    out += fmt::format("bonds           {} (coordination {:.3f}), {} wall(s)\n", net.bars.size(),
                       2.0 * static_cast<double>(net.bars.size()) /
                           static_cast<double>(std::max<std::size_t>(1, pm.radius.size())),
                       model.rotational.walls.size());
  } else {
    out += fmt::format("modules         {} x {} x {} ({} kept), Lc = {:g} m\n",
                       spec.lattice.modules[0], spec.lattice.modules[1], spec.lattice.modules[2],
                       model.lattice.modules, spec.lattice.spacing);
    out += fmt::format("nodes           {}\n", net.nodes.size());
    out += fmt::format(
        "bars            {} (edge {}, centre {}, diagonal {}, mirror {}), {} start broken\n",
        net.bars.size(), k[0], k[1], k[2], model.lattice.mirror_bars, model.lattice.notched_bars);
  }
  out += fmt::format("mass            {:.6g} kg\n", model.total_mass());
  out += fmt::format("critical dt     {:.6g} s (power iteration on M^-1 K)\n",
                     sim->critical_time_step());
  out += fmt::format(
      "time step       {:.6g} s ({})\n", sim->dt(),
      spec.solver.time_step > 0 ? "given" : fmt::format("{} x critical", spec.solver.safety));
  out += fmt::format("end time        {:g} s, {:.0f} steps\n", spec.solver.end_time, steps);
  out += fmt::format("memory          {:.1f} MB in nodes and bars, {:.1f} B per bar\n",
                     static_cast<double>(net.memory_bytes()) / 1e6,
                     static_cast<double>(net.memory_bytes()) /
                         static_cast<double>(std::max<std::size_t>(1, net.bars.size())));
  out += fmt::format("boundary        {} prescribed motion(s), {} applied force(s), {} probe(s)\n",
                     model.motions.size(), model.forces.size(), model.probes.size());
  return out;
}

int default_thread_count(std::size_t bars) {
  const std::size_t by_size = std::max<std::size_t>(1, bars / kBarsPerThread);
  return static_cast<int>(
      std::min<std::size_t>(by_size, static_cast<std::size_t>(omp_get_num_procs())));
}

// Everything a run keeps between its steps: the model and the simulation, the outputs, the
// running maxima.  The members are set up in the order the run needs them (see the constructor).
struct ExplicitRun::Impl {
  Impl(const CaseSpec& spec, const RunOptions& opt);

  void record();
  void write_snapshot();
  void flush_outputs();
  void write_checkpoint_file();
  void fill_summary(const std::string& status, const EnergyLedger& e, double wall);
  void write_summary(const std::string& status, const EnergyLedger& e, double wall);
  // An OutputError stopped the run: the outputs closed as far as they go, the summary says so.
  void end_with_output_error(const std::string& what);
  // Any other exception (a bug, exit code 1): the summary says "internal_error", not "running".
  void note_internal_error(const std::string& what);
  bool step_once();  // one pass of the loop; false when the run stopped (blow-up, signal)
  std::vector<double> snapshot_stress();
  void print_progress();

  RunOptions opt;
  Clock::time_point wall0 = Clock::now();
  Model model;
  int threads = 1;
  std::unique_ptr<Simulation> sim;
  std::filesystem::path dir;
  // Held from the checks of the folder to the end (declared before the outputs: released after
  // they are closed).
  std::optional<detail::OutputLock> lock;
  std::uint64_t id = 0;
  std::uint64_t case_as_run_id = 0;  // of DIR/case.toml as written (Checkpoint)
  std::optional<Checkpoint> restart_cp;
  RunMetadata meta;
  std::size_t recorded_motions = 0;
  std::vector<double> peak_wall_force;
  std::int64_t total_steps = 1, every_snapshot = 1, every_energy = 1;
  std::optional<ResultsWriter> writer;
  bool particle_run = false;
  CsvSeries energy_csv, reaction_csv;
  // The step whose snapshot is already written (a restart's first step: a checkpoint follows a
  // snapshot; or the step of a checkpoint taken between snapshots); -1: none.
  std::int64_t snapshot_written_at = -1;
  double wall_before = 0.0;  // wall time of the run's earlier parts (restarts)
  nlohmann::json summary;
  double max_rel_error = 0.0;
  bool tty = false;
  Clock::time_point last_progress, last_checkpoint;
  // Checkpoints also every tenth of the run's steps (taken at the first snapshot after, at least
  // kLeastSecondsBetweenProgressCheckpoints apart), so a short run killed before
  // checkpoint_wall_seconds can be continued too.
  std::int64_t last_checkpoint_step = 0, checkpoint_every_steps = 1;
  std::int64_t first_step = 0;
  RunStatus status = RunStatus::completed;
  bool stopped = false;   // blow-up or signal: no further steps
  bool finished = false;  // finish() done
  std::string blowup;
  ExplicitRun::RecordObserver record_observer;
};

ExplicitRun::Impl::Impl(const CaseSpec& spec, const RunOptions& options)
    : opt(options), model(build_model(spec)) {
  threads = opt.threads > 0 ? opt.threads : default_thread_count(model.network().bars.size());
  sim = make_simulation(model, threads);
  if (opt.handle_signals && detail::stop_signal() != 0) throw InterruptedAtStartUp{};
  const Network& net = model.network();
  dir = opt.out_dir;
  id = fingerprint(opt.case_text, opt.overrides);
  // A restart checks its checkpoint before it changes anything in the directory (reopening the
  // results cuts them back to the checkpoint).
  if (opt.restart) {
    // Locked first: another run may be writing the checkpoint, or going on without one yet.
    if (std::filesystem::is_directory(dir)) lock.emplace(dir);
    if (!std::filesystem::exists(dir / "checkpoint.h5")) {
      throw CaseError(fmt::format("{}: --restart {}: there is no checkpoint {} to continue from",
                                  spec.source, dir.string(), (dir / "checkpoint.h5").string()));
    }
    restart_cp = read_checkpoint(dir);
    // The run's own case with its overrides, or DIR/case.toml (the case as run) without any.
    const bool same_run =
        restart_cp->run_fingerprint == id ||
        (restart_cp->case_as_run_fingerprint != 0 && restart_cp->case_as_run_fingerprint == id);
    if (!same_run) {
      throw CaseError(fmt::format(
          "{}: --restart {}: the checkpoint belongs to another case or other --set overrides",
          spec.source, dir.string()));
    }
    id = restart_cp->run_fingerprint;  // later checkpoints keep the run's identity
    case_as_run_id = restart_cp->case_as_run_fingerprint;
  } else {
    detail::prepare_output_dir(dir);
    detail::check_case_file_kept(dir, spec.source, opt.overrides);
    lock.emplace(dir);
  }

  meta.case_name = spec.name;
  meta.spacing = net.spacing;
  meta.time_step = sim->dt();
  meta.critical_time_step = sim->critical_time_step();
  for (const auto& m : model.motions) meta.motion_names.push_back(m.name);
  // Walls are recorded like prescribed motions, after them: wall_<name>_force (normal force on
  // the specimen) and wall_<name>_displacement (along the wall's normal).
  for (const auto& w : model.rotational.walls) meta.motion_names.push_back("wall_" + w.name);
  // The impactor after the walls: its force on the specimen and its travel along v0.
  if (model.rotational.impactor) {
    meta.motion_names.push_back("impactor_" + model.rotational.impactor->name);
  }
  for (const auto& p : model.probes) meta.probe_names.push_back(p.name);
  if (model.particles) meta.particle_radius = model.particles->radius;
  recorded_motions = meta.motion_names.size();
  peak_wall_force.assign(model.rotational.walls.size() + (model.rotational.impactor ? 1 : 0), 0.0);

  total_steps = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::ceil(spec.solver.end_time / sim->dt() - 1e-9)));
  every_snapshot = steps_for(spec.output.snapshot_interval, sim->dt(), total_steps, 20);
  every_energy = steps_for(spec.output.energy_interval, sim->dt(), total_steps, 200);

  particle_run = model.particles.has_value();
  const auto rcols = reaction_columns(meta.motion_names, meta.probe_names);
  if (opt.restart) {
    Checkpoint& cp = *restart_cp;
    // Results that do not match their checkpoint are a bad input, like the checkpoint itself.
    try {
      writer.emplace(ResultsWriter::reopen(dir, net, meta, cp.counts));
      energy_csv =
          CsvSeries::reopen(dir / "energy.csv", energy_columns(particle_run), cp.csv_energy_rows);
      reaction_csv = CsvSeries::reopen(dir / "reactions.csv", rcols, cp.csv_reading_rows);
    } catch (const OutputError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw CaseError(fmt::format("--restart {}: {}", dir.string(), e.what()));
    }
    wall_before = cp.wall_seconds;
    snapshot_written_at = cp.state.step;
    last_checkpoint_step = cp.state.step;
    sim->load_state(std::move(cp.state));
    // Only once the folder's results are known to continue (a refused restart changes nothing).
    detail::remove_files_of_an_earlier_run(dir);
  } else {
    detail::remove_files_of_an_earlier_run(dir);
    writer.emplace(dir, net, meta);
    case_as_run_id = fingerprint(detail::write_case_as_run(dir, opt.case_text, opt.overrides,
                                                           spec.source, spec.resolved_toml),
                                 {});
    energy_csv = CsvSeries::create(dir / "energy.csv", energy_columns(particle_run));
    reaction_csv = CsvSeries::create(dir / "reactions.csv", rcols);
    std::filesystem::remove(dir / "checkpoint.h5");
  }
  if (opt.restart) max_rel_error = restart_cp->max_relative_balance_error;

  if (opt.handle_signals) detail::install_stop_handlers();
  checkpoint_every_steps = std::max<std::int64_t>(1, total_steps / 10);
  write_summary("running", EnergyLedger{}, 0.0);

  tty = isatty(STDERR_FILENO) != 0;
  last_progress = Clock::now();
  last_checkpoint = Clock::now();
  first_step = sim->state().step;
}

// The virial stress of the particles at the snapshot's t_n (particles/particle_stress.hpp): one
// extra force evaluation without commit per snapshot (measure(); the state is unchanged),
// unless the stress criterion computes it every step anyway.
std::vector<double> ExplicitRun::Impl::snapshot_stress() {
  if (!particle_run) return {};
  BondedParticleForces& particles = *bonded_particles(*sim);
  particles.request_particle_stress(true);
  sim->measure();
  particles.request_particle_stress(false);
  return particles.particle_stress();
}

void ExplicitRun::Impl::write_snapshot() {
  writer->write_snapshot(sim->state(), model.network(), sim->bar_damage(), snapshot_stress());
}

void ExplicitRun::Impl::flush_outputs() {
  writer->flush();
  energy_csv.flush();
  reaction_csv.flush();
}

void ExplicitRun::Impl::write_summary(const std::string& status_text, const EnergyLedger& e,
                                      double wall) {
  fill_summary(status_text, e, wall);
  detail::write_json_atomically(dir / "summary.json", summary);
}

void ExplicitRun::Impl::end_with_output_error(const std::string& what) {
  stopped = true;
  finished = true;
  status = RunStatus::output_error;
  if (opt.progress && tty) std::fprintf(stderr, "\n");
  std::fprintf(stderr, "ldem: error: %s\n", what.c_str());
  // Closed as far as they go: results.h5 keeps what its last flush wrote, the CSV files end at
  // a whole row; the last checkpoint (if any) still continues the run (--restart).
  try {
    if (writer) writer->close();
  } catch (const std::exception&) {
  }
  for (CsvSeries* csv : {&energy_csv, &reaction_csv}) {
    try {
      csv->close();
    } catch (const std::exception&) {
    }
  }
  try {
    fill_summary("output_error", sim->last_ledger(), wall_before + seconds_since(wall0));
  } catch (const std::exception&) {
  }
  const bool resumable = std::filesystem::exists(dir / "checkpoint.h5");
  summary["restart"] = resumable ? "possible from checkpoint.h5 once there is room: --restart"
                                 : "no checkpoint: run the case again";
  detail::write_summary_after_output_error(dir, summary, what);
  std::fprintf(stderr,
               "ldem: the run stopped at step %lld: its output could not be written; what was "
               "written before is in %s%s\n",
               static_cast<long long>(sim->state().step), dir.string().c_str(),
               resumable ? " (--restart continues from its last checkpoint)" : "");
}

void ExplicitRun::Impl::note_internal_error(const std::string& what) {
  stopped = true;
  finished = true;
  try {
    flush_outputs();
  } catch (const std::exception&) {
  }
  try {
    fill_summary("internal_error", sim->last_ledger(), wall_before + seconds_since(wall0));
    summary["error"] = what;
    detail::write_json_atomically(dir / "summary.json", summary);
  } catch (const std::exception&) {
    std::fprintf(stderr, "ldem: error: %s could not be written\n",
                 (dir / "summary.json").string().c_str());
  }
}

void ExplicitRun::Impl::fill_summary(const std::string& status_text, const EnergyLedger& e,
                                     double wall) {
  const Network& net = model.network();
  summary.update(detail::model_summary(model));
  summary["status"] = status_text;
  summary["solver"] = "explicit";
  summary["steps"] = sim->state().step;
  summary["time"] = sim->state().time;
  summary["dt"] = sim->dt();
  summary["critical_dt"] = sim->critical_time_step();
  summary["threads"] = threads;
  summary["wall_seconds"] = wall;
  summary["broken_bars"] = sim->broken_bar_count();
  if (model.rotational.failure.enabled) {
    summary["stress_criterion"] = {
        {"tensile_strength", model.rotational.failure.tensile_strength},
        {"compressive_strength", model.rotational.failure.compressive_strength},
        {"broken_bonds", bonded_particles(*sim)->stress_broken_bonds()}};
  }
  if (net.bars.crushable()) summary["crushed_bars"] = sim->crushed_bar_count();
  summary["overrides"] = opt.overrides;
  summary["energy"] = detail::energy_summary(e, max_rel_error);
  if (model.grains) summary["texture"] = detail::grain_summary(model, sim->state());
}

void ExplicitRun::Impl::record() {
  const EnergyLedger& e = sim->last_ledger();
  max_rel_error = std::max(max_rel_error, e.relative_balance_error());
  writer->write_energy(e);
  const std::vector<double> erow = energy_row(e, particle_run);
  energy_csv.append(erow);
  // The reading with the walls inserted after the motions (see meta.motion_names).
  const Reading& r = sim->last_reading();
  Reading reading = r;
  if (!r.wall_force.empty()) {
    const std::size_t m = model.motions.size();
    reading.reaction.insert(reading.reaction.begin() + static_cast<std::ptrdiff_t>(m),
                            r.wall_force.begin(), r.wall_force.end());
    reading.displacement.insert(reading.displacement.begin() + static_cast<std::ptrdiff_t>(m),
                                r.wall_displacement.begin(), r.wall_displacement.end());
  }
  for (std::size_t w = 0; w < peak_wall_force.size(); ++w) {
    peak_wall_force[w] = std::max(peak_wall_force[w], r.wall_force[w]);
  }
  writer->write_reading(reading);
  const std::vector<double> rrow = reaction_row(reading, recorded_motions, model.probes.size());
  reaction_csv.append(rrow);
  if (record_observer) record_observer(erow, rrow);
}

void ExplicitRun::Impl::write_checkpoint_file() {
  flush_outputs();
  Checkpoint cp;
  cp.state = sim->state();
  cp.counts = writer->counts();
  cp.csv_energy_rows = energy_csv.rows();
  cp.csv_reading_rows = reaction_csv.rows();
  cp.run_fingerprint = id;
  cp.case_as_run_fingerprint = case_as_run_id;
  cp.max_relative_balance_error = max_rel_error;
  cp.wall_seconds = wall_before + seconds_since(wall0);
  write_checkpoint(dir, cp);
}

void ExplicitRun::Impl::print_progress() {
  last_progress = Clock::now();
  const double wall = seconds_since(wall0);
  const double rate = static_cast<double>(sim->state().step - first_step) / std::max(wall, 1e-9);
  const double eta = static_cast<double>(total_steps - sim->state().step) / std::max(rate, 1e-9);
  std::fprintf(stderr,
               "%s[ldem] t = %.4g / %.4g s  step %lld/%lld  %.0f steps/s  ETA %.0f s  broken "
               "%zu  balance %.2e%s",
               tty ? "\r" : "", sim->state().time, model.spec.solver.end_time,
               static_cast<long long>(sim->state().step), static_cast<long long>(total_steps), rate,
               eta, sim->broken_bar_count(), max_rel_error, tty ? "   " : "\n");
  std::fflush(stderr);
}

bool ExplicitRun::Impl::step_once() {
  const std::int64_t n = sim->state().step;
  // A checkpoint is taken right after a snapshot, so a restart resumes after it.
  if (n % every_snapshot == 0 && n != snapshot_written_at) {
    write_snapshot();
    writer->write_xdmf();
    const double since = seconds_since(last_checkpoint);
    if (since >= model.spec.output.checkpoint_wall_seconds ||
        (n - last_checkpoint_step >= checkpoint_every_steps &&
         since >= kLeastSecondsBetweenProgressCheckpoints)) {
      write_checkpoint_file();
      last_checkpoint = Clock::now();
      last_checkpoint_step = n;
    } else {
      flush_outputs();
    }
  }
  const bool rec = n % every_energy == 0;
  if (!sim->step(rec)) {
    status = RunStatus::blowup;
    blowup = sim->blowup_message();
    return false;
  }
  if (rec) {
    record();
    // A runaway: the ledger no longer closes by far more than the scheme's error allows.
    if (sim->energy_runaway()) {
      status = RunStatus::blowup;
      blowup = fmt::format(
          "runaway energy at step {} (t = {:g} s, dt = {:g} s): the energy balance is off by "
          "{:.3g} of the maximum external work",
          n, sim->last_ledger().time, sim->dt(), max_rel_error);
      return false;
    }
  }
  if (opt.handle_signals && detail::stop_signal() != 0) {
    status = RunStatus::interrupted;
    return false;
  }
  if (opt.progress && seconds_since(last_progress) >= 2.0) print_progress();
  return true;
}

ExplicitRun::ExplicitRun(const CaseSpec& spec, const RunOptions& options)
    : impl_(std::make_unique<Impl>(spec, options)) {}

ExplicitRun::~ExplicitRun() = default;

RunStatus ExplicitRun::advance(std::int64_t target_step) {
  Impl& r = *impl_;
  if (r.finished) throw std::logic_error("ExplicitRun::advance after finish()");
  const std::int64_t target = std::min(target_step, r.total_steps);
  try {
    while (!r.stopped && r.sim->state().step < target) {
      if (!r.step_once()) r.stopped = true;
    }
  } catch (const OutputError& e) {
    r.end_with_output_error(e.what());
  } catch (const std::exception& e) {
    r.note_internal_error(e.what());
    throw;
  }
  return r.status;
}

void ExplicitRun::checkpoint() {
  Impl& r = *impl_;
  if (r.finished || r.stopped) throw std::logic_error("ExplicitRun::checkpoint of a stopped run");
  // The restart skips the snapshot of the step it resumes at (a checkpoint follows a snapshot),
  // so write it now if this step is owed one, and not again when the run goes on.
  const std::int64_t n = r.sim->state().step;
  if (n % r.every_snapshot == 0 && n < r.total_steps && n != r.snapshot_written_at) {
    r.write_snapshot();
    r.writer->write_xdmf();
    r.snapshot_written_at = n;
  }
  r.write_checkpoint_file();
  r.last_checkpoint = Clock::now();
  r.last_checkpoint_step = n;
}

RunStatus ExplicitRun::finish() {
  Impl& r = *impl_;
  if (r.finished) return r.status;
  try {
    return finish_outputs();
  } catch (const OutputError& e) {
    r.end_with_output_error(e.what());
    return r.status;
  } catch (const std::exception& e) {
    r.note_internal_error(e.what());
    throw;
  }
}

RunStatus ExplicitRun::finish_outputs() {
  Impl& r = *impl_;
  r.finished = true;
  // Ended before its end step without a blow-up or a signal (a caller that steps the run
  // itself): like a stop by signal, with a checkpoint to continue from.
  if (r.status == RunStatus::completed && r.sim->state().step < r.total_steps) {
    r.status = RunStatus::interrupted;
  }
  if (r.opt.progress && r.tty) std::fprintf(stderr, "\n");
  const CaseSpec& spec = r.model.spec;
  const std::filesystem::path& dir = r.dir;

  EnergyLedger final_ledger = r.sim->last_ledger();
  if (r.status != RunStatus::blowup) {
    r.sim->measure();
    final_ledger = r.sim->last_ledger();
    if (r.status == RunStatus::completed) {
      r.record();
      r.write_snapshot();
    }
    if (r.status == RunStatus::interrupted) {
      // The restart skips the snapshot of the step it resumes at (a checkpoint follows a
      // snapshot), so write it now if this step is owed one.
      const std::int64_t n = r.sim->state().step;
      if (n % r.every_snapshot == 0 && n < r.total_steps && n != r.snapshot_written_at) {
        r.write_snapshot();
      }
      r.write_checkpoint_file();
    }
    r.writer->write_final_state(r.sim->state());
    r.writer->write_xdmf();
  }
  r.writer->close();
  r.energy_csv.close();
  r.reaction_csv.close();
  if (r.status != RunStatus::blowup) {
    try {
      r.summary["fracture"] = observe_fracture(r.model, r.sim->state(), r.sim->bar_damage(), dir);
    } catch (const OutputError&) {
      throw;
    } catch (const std::exception& e) {
      // The run's results stand; only the post-processing failed.
      r.summary["fracture"] = {{"error", e.what()}};
      std::fprintf(stderr, "ldem: warning: fracture post-processing failed: %s\n", e.what());
    }
  }
  const double wall = r.wall_before + seconds_since(r.wall0);
  // A run that completed but whose ledger did not close within output.max_balance_error (of
  // the maximum external work) is not passed off as a good one (exit code 5).
  const double threshold = spec.output.max_balance_error;
  if (r.status == RunStatus::completed && r.max_rel_error > threshold) {
    r.status = RunStatus::balance_error_exceeded;
    r.summary["error"] = fmt::format(
        "the energy balance error reached {:.3g} of the maximum external work, above "
        "output.max_balance_error = {:g}: the results are not trustworthy (time step, load rate "
        "or material values outside what the scheme resolves)",
        r.max_rel_error, threshold);
  }
  r.fill_summary(status_name(r.status), final_ledger, wall);
  r.summary["max_balance_error"] = threshold;
  if (r.status == RunStatus::blowup) r.summary["error"] = r.blowup;
  detail::write_json_atomically(dir / "summary.json", r.summary);
  if (r.status == RunStatus::blowup) {
    std::fprintf(stderr, "ldem: %s\nldem: results up to the last good output are in %s\n",
                 r.blowup.c_str(), dir.string().c_str());
    return r.status;
  }
  if (r.status == RunStatus::balance_error_exceeded) {
    std::fprintf(stderr, "ldem: error: %s\n", r.summary["error"].get<std::string>().c_str());
  }
  // No pictures for a run stopped by a signal: it is asked to end now.
  bool plots = r.opt.plots && spec.output.plots && r.status != RunStatus::interrupted;
  if (plots) {
    const detail::Pictures drawn = detail::draw_pictures(dir);
    plots = drawn == detail::Pictures::drawn;
    if (drawn == detail::Pictures::interrupted) {
      r.status = RunStatus::interrupted;
      r.summary["pictures"] = "interrupted: not all drawn";
      detail::write_json_atomically(dir / "summary.json", r.summary);
    }
  }
  if (!r.opt.report) return r.status;
  std::printf(
      "%s: %s in %.1f s, %lld steps of %.4g s, %zu broken bars, max |balance error| %.3g%% of max "
      "external work\n",
      spec.name.c_str(), status_name(r.status), wall, static_cast<long long>(r.sim->state().step),
      r.sim->dt(), r.sim->broken_bar_count(), 100.0 * r.max_rel_error);
  for (std::size_t w = 0; w < r.peak_wall_force.size(); ++w) {
    const bool ball = w == r.model.rotational.walls.size();
    std::printf(
        "%s %s: peak force on the specimen %.6g N (recorded rows)\n", ball ? "impactor" : "wall",
        ball ? r.model.rotational.impactor->name.c_str() : r.model.rotational.walls[w].name.c_str(),
        r.peak_wall_force[w]);
  }
  std::printf("results: %s/{results.h5, results.xdmf, energy.csv, reactions.csv, summary.json}\n",
              dir.string().c_str());
  if (plots) {
    std::printf("pictures: %s/{damage.png, crack.svg, energy.png}\n", dir.string().c_str());
  }
  return r.status;
}

const Model& ExplicitRun::model() const {
  return impl_->model;
}
const Simulation& ExplicitRun::simulation() const {
  return *impl_->sim;
}
std::int64_t ExplicitRun::end_step() const {
  return impl_->total_steps;
}
RunStatus ExplicitRun::status() const {
  return impl_->status;
}
bool ExplicitRun::stopped() const {
  return impl_->stopped;
}
bool ExplicitRun::finished() const {
  return impl_->finished;
}
const std::filesystem::path& ExplicitRun::out_dir() const {
  return impl_->dir;
}
double ExplicitRun::max_relative_balance_error() const {
  return impl_->max_rel_error;
}

std::int64_t ExplicitRun::record_interval() const {
  return impl_->every_energy;
}
std::vector<std::string> ExplicitRun::energy_column_names() const {
  return energy_columns(impl_->particle_run);
}
std::vector<std::string> ExplicitRun::reaction_column_names() const {
  return reaction_columns(impl_->meta.motion_names, impl_->meta.probe_names);
}
void ExplicitRun::on_record(RecordObserver observer) {
  impl_->record_observer = std::move(observer);
}

RunStatus run_case(const CaseSpec& spec, const RunOptions& opt) {
  // From the start: a Ctrl-C while the model is built is a stop like any other (exit code 3).
  if (opt.handle_signals) detail::install_stop_handlers();
  if (spec.method == SolverMethod::quasi_static) return run_quasi_static(spec, opt);
  std::optional<ExplicitRun> run;
  try {
    run.emplace(spec, opt);
  } catch (const InterruptedAtStartUp&) {
    std::fprintf(stderr, "ldem: interrupted during start-up; nothing was written to %s\n",
                 opt.out_dir.string().c_str());
    return RunStatus::interrupted;
  } catch (const OutputError& e) {
    // The folder could not be set up (read-only, full): nothing of the run is in it.
    std::fprintf(stderr, "ldem: error: %s\n", e.what());
    std::error_code ec;
    if (!opt.restart) {
      // A fresh run's files stopped half-way through their set-up hold nothing to keep (and
      // may be what filled the disk): removed, so that the summary has room.
      for (const char* name : {"results.h5", "energy.csv", "reactions.csv"}) {
        std::filesystem::remove(opt.out_dir / name, ec);
      }
    }
    if (std::filesystem::is_directory(opt.out_dir, ec)) {
      detail::write_summary_after_output_error(opt.out_dir, nlohmann::json::object(), e.what());
    }
    return RunStatus::output_error;
  }
  run->advance(run->end_step());
  return run->finish();
}

}  // namespace ldem
