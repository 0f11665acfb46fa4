// ldem — lattice discrete element method for dynamic fracture.
//
//   ldem run [CASE.toml] [--out DIR] [--set key=value ...] [--threads N] [--restart DIR]
//   ldem info [CASE.toml] [--set key=value ...]
//   ldem export-lammps CASE.toml OUT.data [--set key=value ...]
//   ldem loop DATASET_DIR [--out DIR] [--jobs N] [--resolution auto|test|coarse|normal]
//             [--budget MINUTES] [--effects a,b] [--candidate-curves auto|exact|anchored]
//             [--anchor-scan] [--scheduler ADDRESS]
//   ldem ensemble CASE.toml --n N --perturb SPEC [--out DIR] [--jobs N] [--scheduler ADDRESS] ...
//
// `loop` confronts the model with a measured dataset (validation/measured/FORMAT.md): it runs
// loop/ldem_loop.py with this binary as the simulator (the loop's code is Python: numpy/scipy
// optimisers and matplotlib pictures). `ensemble` runs N seeded realisations of a case and
// reports the distribution of its fracture outputs: loop/ldem_ensemble.py, which reads every
// option itself (`ldem ensemble --help`).
//
// Without CASE, both use the embedded default case (cases/05_notched_plate/case.toml).
#include <omp.h>
#include <unistd.h>

#include <fmt/format.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "../driver/decomposition_info.hpp"
#include "../driver/model.hpp"
#include "../driver/run.hpp"
#include "../io/lammps_export.hpp"
#include "../io/output_error.hpp"
#include "default_case.hpp"
#include "memory_report.hpp"

namespace {

struct Loaded {
  ldem::CaseSpec spec;
  std::string text;
};

Loaded load(const std::string& path, const std::vector<std::string>& overrides) {
  Loaded out;
  if (path.empty()) {
    out.text = ldem::kDefaultCaseText;
    out.spec = ldem::parse_case_text(out.text, "<embedded default case>", overrides);
    return out;
  }
  std::ifstream in(path);
  if (!in) throw ldem::CaseError(path + ": cannot open the case file");
  std::stringstream ss;
  ss << in.rdbuf();
  out.text = ss.str();
  out.spec = ldem::parse_case_file(path, overrides);
  return out;
}

// libgomp reads OMP_WAIT_POLICY once, when it is loaded, before main.  Left unset, its threads
// spin at every barrier; on a machine whose cores are busy with other work a spinning thread holds
// the core that the thread it waits for needs, and a 2-thread run becomes many times slower than a
// 1-thread one (measured on validation/impact_breakage/silc.toml at load 3: 9.6 s spinning, 1.8 s
// passive, 1.2 s on one thread).  So passive waits are ldem's default: with the variable unset,
// ldem sets it and executes itself once more.  The price on an idle machine, where spinning wins:
// +11 % (cases/05), +26 % (silc), +75 % (cases/07, a small model whose step is a few barriers)
// on 2 threads; GOMP_SPINCOUNT=30000 instead kept the idle speed but lost 2-6x under load.  A
// policy the user sets (active, on a dedicated machine) is kept.  The policy changes no result,
// only how threads wait.
//
// glibc reads its tunables at start-up too.  glibc.malloc.hugetlb=1 backs malloc's large blocks
// (the network's columns) with transparent huge pages where the kernel offers them (madvise
// mode): a large model's setup, which pays for every first touch of a 4 KiB page, takes about 7x
// fewer page faults (bench/README.md, setup_bench).  Tunables the user sets are kept; glibc older
// than 2.35 ignores this one.  Neither setting changes a result.
void prefer_passive_waits_and_huge_pages(char** argv) {
  bool set = false;
  if (std::getenv("OMP_WAIT_POLICY") == nullptr && setenv("OMP_WAIT_POLICY", "passive", 1) == 0) {
    set = true;
  }
  if (std::getenv("GLIBC_TUNABLES") == nullptr &&
      setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1) == 0) {
    set = true;
  }
  if (!set) return;
  execv("/proc/self/exe", argv);
  // exec failed (no /proc): run on with the library's default policy
}

// The exit codes of `ldem run` (docs/results_format.md, "Exit codes").
int exit_code(ldem::RunStatus st) {
  switch (st) {
    case ldem::RunStatus::completed:
      return 0;
    case ldem::RunStatus::interrupted:
      return 3;
    case ldem::RunStatus::blowup:
      return 4;
    case ldem::RunStatus::balance_error_exceeded:
      return 5;
    case ldem::RunStatus::output_error:
      return 6;
  }
  return 1;
}

// Hands the command over to a Python script of loop/ with this binary as the simulator (--ldem).
[[noreturn]] void exec_python(const std::string& script_in_loop, std::vector<std::string> args) {
  namespace fs = std::filesystem;
  const std::string script = std::string(LDEM_SOURCE_DIR) + "/loop/" + script_in_loop;
  const std::string self = fs::canonical("/proc/self/exe").string();
  const std::string python = access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
  args.insert(args.begin(), {python, script, "--ldem", self});
  std::vector<char*> argv_exec;
  for (std::string& a : args) argv_exec.push_back(a.data());
  argv_exec.push_back(nullptr);
  std::fflush(stdout);
  execvp(argv_exec[0], argv_exec.data());
  throw std::runtime_error("cannot start " + python + " " + script + ": " + std::strerror(errno));
}

}  // namespace

int main(int argc, char** argv) {
  prefer_passive_waits_and_huge_pages(argv);
  // Under mpirun (an LDEM_MPI build): the MPI world, finalised when main returns.
  const std::unique_ptr<ldem::Communicator> world = ldem::start_world(argc, argv);
  CLI::App app{"ldem: lattice discrete element method for dynamic fracture"};
  app.require_subcommand(1);

  std::string run_case, run_out, restart_dir;
  std::vector<std::string> run_set;
  int run_threads = 0;
  bool quiet = false, no_plots = false;
  CLI::App* run = app.add_subcommand("run", "Run a case and write its results");
  run->add_option("case", run_case, "Case file (TOML); the embedded default case if omitted");
  run->add_option("--out,-o", run_out, "Output directory (default: out/<case name>)");
  run->add_option("--set", run_set, "Override a case key: dotted.key=toml_value (repeatable)");
  run->add_option("--threads,-t", run_threads,
                  "OpenMP threads (default: all cores, one per 20,000 bars at most; more than "
                  "the cores are cut to their number, with a warning)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            const bool digits = !text.empty() && text.size() <= 9 &&
                                std::all_of(text.begin(), text.end(), [](char ch) {
                                  return std::isdigit(static_cast<unsigned char>(ch)) != 0;
                                });
            return digits ? std::string{}
                          : "'" + text +
                                "' is not a thread count: expected a whole number "
                                "from 0 (automatic) to the number of cores";
          },
          "N"));
  run->add_option(
      "--restart", restart_dir,
      "Continue the interrupted run in DIR (its case: CASE, or DIR/case.toml when CASE and --set "
      "are omitted)");
  run->add_flag("--quiet,-q", quiet, "No progress line");
  run->add_flag("--no-plots", no_plots, "Do not draw pictures");

  std::string info_case;
  std::vector<std::string> info_set;
  CLI::App* info = app.add_subcommand("info", "Describe the model a case builds");
  info->add_option("case", info_case, "Case file (TOML); the embedded default case if omitted");
  info->add_option("--set", info_set, "Override a case key: dotted.key=toml_value (repeatable)");
  int info_ranks = 0;
  info->add_option("--ranks", info_ranks,
                   "Also show how the run would be split over N MPI ranks (docs/parallel.md)")
      ->check(CLI::Range(1, 1 << 20));

  std::string export_case, export_out;
  std::vector<std::string> export_set;
  CLI::App* export_lammps = app.add_subcommand(
      "export-lammps",
      "Write the network a case builds as a LAMMPS data file (atom_style bond, bond_style "
      "harmonic, units si)");
  export_lammps->add_option("case", export_case, "Case file (TOML)")->required();
  export_lammps->add_option("out", export_out, "LAMMPS data file to write")->required();
  export_lammps->add_option("--set", export_set,
                            "Override a case key: dotted.key=toml_value (repeatable)");

  std::string loop_dataset, loop_out, loop_resolution = "auto", loop_effects;
  int loop_jobs = 2;
  double loop_budget = 0.0;  // minutes; passed on only when given (the loop's default: budget.py)
  CLI::App* loop = app.add_subcommand(
      "loop",
      "Fit the model to a measured dataset, trace the residual to a missing effect, report");
  loop->add_option("dataset", loop_dataset, "Dataset folder (validation/measured/FORMAT.md)")
      ->required();
  loop->add_option("--out,-o", loop_out, "Output directory (default: out/loop_<dataset folder>)");
  loop->add_option("--jobs,-j", loop_jobs, "Simulations at once (1 or 2)")->check(CLI::Range(1, 2));
  loop->add_option("--resolution", loop_resolution,
                   "Lattice resolution (auto: the finest whose estimated loop time fits --budget)")
      ->check(CLI::IsMember({"auto", "test", "coarse", "normal"}));
  CLI::Option* loop_budget_option =
      loop->add_option("--budget", loop_budget,
                       "Loop time budget [min] (default: the loop's own, 15 min)")
          ->check(CLI::PositiveNumber);
  loop->add_option("--effects", loop_effects, "Comma-separated subset of the candidate effects");
  bool loop_event_steps = false;
  loop->add_flag("--event-steps", loop_event_steps,
                 "Quasi-static runs in event steps (curves independent of the increment; 10-30x "
                 "slower)");
  bool loop_anchor_scan = false;
  loop->add_flag(
      "--anchor-scan", loop_anchor_scan,
      "On the anchored path, also scan the l_ch nodes around the walk's (about twice the "
      "candidates' runs; loop/README.md)");
  std::string loop_candidate_curves = "auto";
  loop->add_option("--candidate-curves", loop_candidate_curves,
                   "How candidates' curves are made: auto (exact when a run costs under 0.5 CPU-s, "
                   "else anchored), exact, anchored (loop/README.md)")
      ->check(CLI::IsMember({"auto", "exact", "anchored"}));
  std::string loop_scheduler;
  loop->add_option("--scheduler", loop_scheduler,
                   "Run the simulations on the Dask distributed cluster at ADDRESS "
                   "(loop/ldemloop/executor.py)");

  CLI::App* ensemble = app.add_subcommand(
      "ensemble",
      "Run N seeded realisations of a case and report the distribution of its fracture outputs");
  // Every option (and --help) goes to loop/ldem_ensemble.py, which reads them.
  ensemble->allow_extras();
  ensemble->set_help_flag();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help prints and exits 0; a bad command line is a bad input like any other: exit code 2.
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*run) {
      // More threads than cores only wait for each other (--threads 1000 ran 70x slower).
      if (const int cores = omp_get_num_procs(); run_threads > cores) {
        std::fprintf(stderr,
                     "ldem: warning: --threads %d is more than the %d cores of this machine: "
                     "using %d\n",
                     run_threads, cores, cores);
        run_threads = cores;
      }
      // `--restart DIR` alone continues the run in DIR with the case it ran (DIR/case.toml, which
      // its checkpoint accepts whatever case and overrides the run was started with).
      if (!restart_dir.empty() && run_case.empty() && run_set.empty() &&
          std::filesystem::is_regular_file(std::filesystem::path(restart_dir) / "case.toml")) {
        run_case = (std::filesystem::path(restart_dir) / "case.toml").string();
      }
      Loaded c = load(run_case, run_set);
      ldem::RunOptions opt;
      opt.threads = run_threads;  // 0: chosen by the model's size (ldem::default_thread_count)
      opt.restart = !restart_dir.empty();
      opt.out_dir = opt.restart ? restart_dir : (run_out.empty() ? "out/" + c.spec.name : run_out);
      if (opt.restart && !run_out.empty() && run_out != restart_dir) {
        throw ldem::CaseError("--out and --restart name different directories: " + run_out +
                              " and " + restart_dir);
      }
      opt.progress = !quiet;
      opt.plots = !no_plots;
      opt.case_text = c.text;
      opt.overrides = run_set;
      if (world && world->size() > 1) opt.world = world.get();
      const ldem::RunStatus st = ldem::run_case(c.spec, opt);
      return exit_code(st);
    }
    if (*loop) {
      namespace fs = std::filesystem;
      std::string out = loop_out;
      if (out.empty()) {
        out = "out/loop_" + fs::path(loop_dataset).lexically_normal().filename().string();
        if (out == "out/loop_")
          out += fs::path(loop_dataset).lexically_normal().parent_path().filename().string();
      }
      std::vector<std::string> args{
          loop_dataset,   "--out",        out, "--jobs", std::to_string(loop_jobs),
          "--resolution", loop_resolution};
      if (loop_budget_option->count() > 0) {
        args.push_back("--budget");
        args.push_back(fmt::format("{}", loop_budget));
      }
      if (loop_event_steps) args.push_back("--event-steps");
      if (loop_anchor_scan) args.push_back("--anchor-scan");
      if (loop_candidate_curves != "auto") {
        args.push_back("--candidate-curves");
        args.push_back(loop_candidate_curves);
      }
      if (!loop_effects.empty()) {
        args.push_back("--effects");
        args.push_back(loop_effects);
      }
      if (!loop_scheduler.empty()) {
        args.push_back("--scheduler");
        args.push_back(loop_scheduler);
      }
      exec_python("ldem_loop.py", args);
    }
    if (*ensemble) exec_python("ldem_ensemble.py", ensemble->remaining());
    if (*export_lammps) {
      Loaded c = load(export_case, export_set);
      const ldem::Model model = ldem::build_model(c.spec);
      ldem::LammpsExport e;
      try {
        e = ldem::write_lammps_data(model.network(), export_out, c.spec.name);
      } catch (const std::invalid_argument& err) {
        throw ldem::CaseError(export_case + ": " + err.what());
      }
      std::printf(
          "%s: %zu atoms (%zu types), %zu bonds (%zu types); left out: %zu broken bars, %zu "
          "mirror bars\n",
          export_out.c_str(), e.atoms, e.atom_types, e.bonds, e.bond_types, e.broken_bars,
          e.mirror_bars);
      return 0;
    }
    if (*info) {
      Loaded c = load(info_case, info_set);
      // Before the model is built (a large packing takes minutes to generate).
      const ldem::ModelEstimate estimate = ldem::estimate_model(c.spec);
      std::printf("estimate        %s\n", ldem::describe_estimate(estimate).c_str());
      std::fputs(ldem::describe_memory_prediction(estimate).c_str(), stdout);
      std::fflush(stdout);
      std::fputs(ldem::describe_case(c.spec, 1).c_str(), stdout);
      if (info_ranks > 0) {
        std::fputs(ldem::describe_decomposition(ldem::build_model(c.spec), info_ranks).c_str(),
                   stdout);
      }
      return 0;
    }
  } catch (const ldem::CaseError& e) {
    std::fprintf(stderr, "ldem: error: %s\n", e.what());
    return 2;
  } catch (const ldem::OutputError& e) {
    std::fprintf(stderr, "ldem: error: %s\n", e.what());
    return 6;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ldem: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
