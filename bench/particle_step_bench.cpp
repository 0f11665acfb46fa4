// particle_step_bench: per-step wall time of the bonded-particle step
// (particles/bonded_particle_forces) on one specimen that ESyS-Particle reads too
// (bench/esys/README.md).
//
//   particle_step_bench make DIR [--particles-side S] [--tolerance T] [--seed N] [--order O]
//     generates a 3D box of S·R_max per side (R = 0.25–1 mm, 1:4), numbers the particles in
//     Morton (Z-curve) order of their centres on a grid of R_max cells (O = 1, the default; O = 0
//     keeps the generator's insertion order, which is spatially random), bonds every pair with
//     gap ≤ T·min(r_i, r_j), and writes DIR/specimen.h5 (particles/packing_hdf5.hpp) and
//     DIR/specimen.geo (ESyS-Particle "LSMGeometry 1.2" text: particles "x y z r id tag", then
//     the same bond list "id_i id_j tag"), so both codes step the same particles and bonds.
//   particle_step_bench run DIR [--tolerance T] [--steps N] [--threads K] [--warmup W]
//     reads DIR/specimen.h5 through a case file (particles.file), bonds with the same T, loads it
//     between two rigid walls (the top one moving down at 0.05 m/s), and times N steps of
//     Simulation::step(false) after W warm-up steps.  Prints one line "key=value ...".
// A program, not a test: it prints what it measures and checks nothing but the bond count.
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "driver/model.hpp"
#include "io/case_spec.hpp"
#include "particles/neighbours.hpp"
#include "particles/packing.hpp"
#include "particles/packing_hdf5.hpp"

using namespace ldem;

namespace {

constexpr double kMinRadius = 0.25e-3, kMaxRadius = 1e-3;  // [m], 1:4 as GenGeo

double arg_number(int argc, char** argv, const std::string& key, double fallback) {
  for (int i = 3; i + 1 < argc; ++i) {
    if (key == argv[i]) return std::atof(argv[i + 1]);
  }
  return fallback;
}

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Busy and total jiffies of all cores (/proc/stat): how busy the machine was, whoever ran.
std::pair<double, double> machine_jiffies() {
  std::ifstream stat("/proc/stat");
  std::string cpu;
  stat >> cpu;
  double total = 0.0, idle = 0.0, v = 0.0;
  for (int k = 0; k < 10 && stat >> v; ++k) {
    total += v;
    if (k == 3 || k == 4) idle += v;  // idle, iowait
  }
  return {total - idle, total};
}

// Interleaves the low 21 bits of x, y, z (Morton code).
std::uint64_t morton(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  std::uint64_t code = 0;
  for (int bit = 0; bit < 21; ++bit) {
    code |= ((x >> bit) & 1U) << (3 * bit) | ((y >> bit) & 1U) << (3 * bit + 1) |
            ((z >> bit) & 1U) << (3 * bit + 2);
  }
  return code;
}

// The same packing numbered along the Z curve, so bonded neighbours sit close in memory.
Packing morton_ordered(const Packing& p) {
  std::vector<std::pair<std::uint64_t, std::size_t>> keys(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto cell = [](double v) { return static_cast<std::uint64_t>(v / kMaxRadius); };
    keys[i] = {morton(cell(p.x[i]), cell(p.y[i]), cell(p.z[i])), i};
  }
  std::sort(keys.begin(), keys.end());
  Packing q;
  q.dimension = p.dimension;
  for (const auto& [code, i] : keys) q.add(p.x[i], p.y[i], p.z[i], p.radius[i]);
  return q;
}

int make(const std::filesystem::path& dir, double side, double tolerance, std::uint64_t seed,
         bool ordered) {
  std::filesystem::create_directories(dir);
  const double length = side * kMaxRadius;
  PackingSpec spec;
  spec.min_radius = kMinRadius;
  spec.max_radius = kMaxRadius;
  spec.seed = seed;
  const auto t0 = std::chrono::steady_clock::now();
  const Packing generated = generate_packing(box_region({0, 0, 0}, {length, length, length}), spec);
  const Packing p = ordered ? morton_ordered(generated) : generated;
  const double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto pairs = find_close_pairs(p, tolerance);
  write_packing_hdf5(p, (dir / "specimen.h5").string(), static_cast<std::int64_t>(seed));
  // ESyS-Particle geometry (the "LSMGeometry 1.2" header its readGeometry takes, as written by
  // its own GenGeo/dump2geo: bounding box, periodicity, dimension, particles, connections).
  std::FILE* geo = std::fopen((dir / "specimen.geo").c_str(), "w");
  if (!geo) throw std::runtime_error((dir / "specimen.geo").string() + ": cannot write");
  std::fprintf(geo, "LSMGeometry 1.2\nBoundingBox 0 0 0 %.17g %.17g %.17g\n", length, length,
               length);
  std::fprintf(geo, "PeriodicBoundaries 0 0 0\nDimension 3D\nBeginParticles\nSimple\n%zu\n",
               p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::fprintf(geo, "%.17g %.17g %.17g %.17g %zu 0\n", p.x[i], p.y[i], p.z[i], p.radius[i], i);
  }
  std::fprintf(geo, "EndParticles\nBeginConnect\n%zu\n", pairs.size());
  for (const ParticlePair& pr : pairs) std::fprintf(geo, "%u %u 0\n", pr.i, pr.j);
  std::fprintf(geo, "EndConnect\n");
  std::fclose(geo);
  std::printf(
      "particles=%zu bonds=%zu coordination=%.3f side=%.6g tolerance=%g seed=%llu "
      "generation_s=%.2f order=%s\n",
      p.size(), pairs.size(),
      2.0 * static_cast<double>(pairs.size()) / static_cast<double>(p.size()), length, tolerance,
      static_cast<unsigned long long>(seed), gen_s, ordered ? "morton" : "insertion");
  return 0;
}

int run(const std::filesystem::path& dir, double tolerance, int steps, int threads, int warmup) {
  const Packing p = read_packing_hdf5((dir / "specimen.h5").string());
  double top = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.y[i] + p.radius[i]);
  const std::string text = fmt::format(R"([case]
name = "particle_step_bench"
[particles]
dimension = 3
density = 2500.0
file = "specimen.h5"
bond_gap_tolerance = {}
[particles.bond]
young_modulus = 30e9
poisson_ratio = 0.25
radius_factor = 1.0
tensile_strength = 30e6
fracture_energy = 500.0
[particles.contact]
law = "linear"
friction = 0.5
[[wall]]
name = "top"
point = [0.0, {:.17g}, 0.0]
normal = [0.0, -1.0, 0.0]
velocity = [0.0, -0.05, 0.0]
[[wall]]
name = "bottom"
point = [0.0, 0.0, 0.0]
normal = [0.0, 1.0, 0.0]
[solver]
end_time = 1.0
damping = 0.0
)",
                                       tolerance, top);
  const auto tb = std::chrono::steady_clock::now();
  const Model model = build_model(parse_case_text(text, (dir / "bench.toml").string()));
  auto sim = make_simulation(model, threads);
  const double setup_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - tb).count();
  for (int s = 0; s < warmup; ++s) sim->step(false);
  const auto [busy0, total0] = machine_jiffies();
  const double c0 = cpu_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < steps; ++s) {
    if (!sim->step(false)) {
      std::fprintf(stderr, "%s\n", sim->blowup_message().c_str());
      return 1;
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = cpu_seconds() - c0;
  const auto [busy1, total1] = machine_jiffies();
  // Cores the whole machine kept busy during the timed steps: with cpu_per_wall, how much of the
  // machine other processes took.
  const double busy_cores = (busy1 - busy0) / std::max(total1 - total0, 1.0) *
                            static_cast<double>(std::max(1U, std::thread::hardware_concurrency()));
  const std::size_t bonds = model.network().bars.size();
  // The bond loop's parallel grain (Network::arrange_slabs): slabs and the bonds of the largest.
  const auto& slab_begin = model.network().bars.slab_begin;
  const std::size_t slabs = slab_begin.size() - 1;
  std::size_t largest_slab = 0;
  for (std::size_t s = 0; s < slabs; ++s)
    largest_slab = std::max(largest_slab, slab_begin[s + 1] - slab_begin[s]);
  // A checksum of the state, to compare builds bit for bit (printed with all digits).
  double checksum = 0.0;
  const auto& st = sim->state();
  for (std::size_t i = 0; i < st.x.size(); ++i) checksum += st.x[i] * 1e3 + st.vx[i];
  for (std::size_t i = 0; i < st.y.size(); ++i) checksum += st.y[i] * 1e3 + st.vy[i];
  std::printf(
      "code=ldem particles=%zu bonds=%zu threads=%d steps=%d dt=%.6g setup_s=%.2f "
      "wall_s=%.4f step_ms=%.4f bond_updates_per_s=%.4g cpu_per_wall=%.2f machine_busy_cores=%.2f "
      "contacts=%zu candidates=%zu list_builds=%zu broken=%zu slabs=%zu largest_slab=%zu "
      "checksum=%.17g\n",
      model.network().nodes.size(), bonds, threads, steps, sim->dt(), setup_s, wall,
      1e3 * wall / steps, static_cast<double>(bonds) * steps / wall, cpu / wall, busy_cores,
      bonded_particles(*sim)->active_contacts(), bonded_particles(*sim)->contact_candidates(),
      bonded_particles(*sim)->neighbour_list_builds(), sim->broken_bar_count(), slabs, largest_slab,
      checksum);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s make|run DIR [options] (see the source header)\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  const std::filesystem::path dir = argv[2];
  const double tolerance = arg_number(argc, argv, "--tolerance", 1e-6);
  try {
    if (mode == "make") {
      return make(dir, arg_number(argc, argv, "--particles-side", 26.5), tolerance,
                  static_cast<std::uint64_t>(arg_number(argc, argv, "--seed", 1)),
                  arg_number(argc, argv, "--order", 1) != 0.0);
    }
    if (mode == "run") {
      return run(dir, tolerance, static_cast<int>(arg_number(argc, argv, "--steps", 200)),
                 static_cast<int>(arg_number(argc, argv, "--threads", 2)),
                 static_cast<int>(arg_number(argc, argv, "--warmup", 5)));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
  return 2;
}
