// setup_bench: the setup cost of a large lattice run, timed part by part.
//
//   setup_bench [--modules NX NY NZ] [--repeat R] [--threads T ...]
//
// The model is bar_update_bench's (a box of NX × NY × NZ cubic modules, Lc = 50 µm, the PMMA of
// tests/test_models.hpp; default 100 × 100 × 70: 9.82 M bars, 1.42 M nodes).  Timed, best of R
// (default 2) for each thread count T (default 1 and 2):
//   build  — build_cubic_lattice: nodes, bars, slab arrangement;
//   dt     — critical_time_step, the power iteration of solver/time_step.cpp;
//   and after the first thread count's rows, as the "before": the serial power iteration it
//   replaced (solver/serial_time_step.hpp), whose time step must have the same bits.
// The first row is the process's first build; a later one reuses memory the process has already
// paged in, and is faster than the build of a run.
// Each row also gives seconds per 1e7 bars and cpu/wall (CPU seconds of all threads over wall
// seconds; below the thread count, another process had a core).  Printed for checking, not timed: a
// digest (FNV-1a) of every node and bar column as built and the critical time step's bits (%a),
// which must be the same at every thread count and before and after a change of the setup code that
// keeps results.
#include <fmt/core.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "lattice/cubic_lattice.hpp"
#include "lattice/sample_blocks.hpp"
#include "solver/serial_time_step.hpp"
#include "solver/time_step.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
// CPU seconds of the process (all threads): under load from other processes, wall time measures
// the machine, cpu/wall shows how much of it the part had.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Options {
  std::array<int, 3> modules{100, 100, 70};
  int repeat = 2;
  std::vector<int> threads;
};

[[noreturn]] void usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--modules NX NY NZ] [--repeat R] [--threads T ...]\n", argv0);
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--modules" && i + 3 < argc) {
      for (int d = 0; d < 3; ++d) o.modules[d] = std::atoi(argv[++i]);
    } else if (a == "--repeat" && i + 1 < argc) {
      o.repeat = std::atoi(argv[++i]);
    } else if (a == "--threads") {
      while (i + 1 < argc && argv[i + 1][0] != '-') o.threads.push_back(std::atoi(argv[++i]));
    } else {
      usage(argv[0]);
    }
  }
  if (o.threads.empty()) o.threads = {1, 2};
  if (o.modules[0] < 1 || o.modules[1] < 1 || o.modules[2] < 1 || o.repeat < 1) usage(argv[0]);
  for (int t : o.threads)
    if (t < 1) usage(argv[0]);
  return o;
}

// FNV-1a over the bytes of a column.
template <class T>
void digest(std::uint64_t& h, const std::vector<T>& v) {
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  for (std::size_t i = 0; i < v.size() * sizeof(T); ++i) h = (h ^ p[i]) * 0x100000001b3ull;
}

std::uint64_t network_digest(const ldem::Network& net) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  digest(h, net.nodes.x);
  digest(h, net.nodes.y);
  digest(h, net.nodes.z);
  digest(h, net.nodes.mass);
  const ldem::Bars& b = net.bars;
  digest(h, b.node_a);
  digest(h, b.node_b);
  digest(h, b.rest_length);
  digest(h, b.inverse_rest_length);
  digest(h, b.stiffness);
  digest(h, b.peak_strain);
  digest(h, b.ultimate_strain);
  digest(h, b.fracture_area);
  digest(h, b.kind);
  digest(h, b.slab_begin);
  digest(h, net.initial_max_strain);
  return h;
}

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);
  const ldem::MaterialSpec mat = ldem::samples::pmma();
  const ldem::LatticeSpec spec = ldem::samples::box(opt.modules[0], opt.modules[1], opt.modules[2]);
  fmt::print("ldem setup_bench: {} x {} x {} modules, Lc = {:g} m, best of {}\n", opt.modules[0],
             opt.modules[1], opt.modules[2], spec.spacing, opt.repeat);
  fmt::print(
      "| part | threads | seconds | s per 1e7 bars | cpu/wall | check |\n"
      "|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (int threads : opt.threads) {
    omp_set_num_threads(threads);
    double build_s = 1e300, dt_s = 1e300, build_load = 0.0, dt_load = 0.0;
    std::uint64_t h = 0;
    std::size_t bars = 0;
    ldem::CriticalStep cs;
    ldem::LatticeModel model;
    for (int r = 0; r < opt.repeat; ++r) {
      model = ldem::LatticeModel{};  // each build starts without a network, as in a run
      Clock::time_point t0 = Clock::now();
      double c0 = cpu_seconds();
      model = ldem::build_cubic_lattice(spec, mat);
      if (const double t = seconds_since(t0); t < build_s) {
        build_s = t;
        build_load = (cpu_seconds() - c0) / t;
      }
      bars = model.network.bars.size();
      h = network_digest(model.network);
      t0 = Clock::now();
      c0 = cpu_seconds();
      cs = ldem::critical_time_step(model.network, 0.0);
      if (const double t = seconds_since(t0); t < dt_s) {
        dt_s = t;
        dt_load = (cpu_seconds() - c0) / t;
      }
    }
    const double per = 1e7 / static_cast<double>(bars);
    fmt::print(
        "| build_cubic_lattice ({} bars) | {} | {:.2f} | {:.2f} | {:.2f} | digest {:016x} |\n",
        bars, threads, build_s, build_s * per, build_load, h);
    char bits[64];
    std::snprintf(bits, sizeof bits, "%a", cs.time_step);
    fmt::print("| critical_time_step ({} iterations) | {} | {:.2f} | {:.2f} | {:.2f} | dt {} s |\n",
               cs.iterations, threads, dt_s, dt_s * per, dt_load, bits);
    if (threads == opt.threads.front()) {
      double ref_s = 1e300, ref_load = 0.0;
      ldem::CriticalStep ref;
      for (int r = 0; r < opt.repeat; ++r) {
        const Clock::time_point t0 = Clock::now();
        const double c0 = cpu_seconds();
        ref = ldem::reference::serial_critical_time_step(model.network, 0.0);
        if (const double t = seconds_since(t0); t < ref_s) {
          ref_s = t;
          ref_load = (cpu_seconds() - c0) / t;
        }
      }
      std::snprintf(bits, sizeof bits, "%a", ref.time_step);
      fmt::print(
          "| serial power iteration, before ({} iterations) | 1 | {:.2f} | {:.2f} | {:.2f} | dt {} "
          "s |\n",
          ref.iterations, ref_s, ref_s * per, ref_load, bits);
    }
    std::fflush(stdout);
  }
  return 0;
}
