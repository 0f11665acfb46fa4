// cases/07_brazilian_particles through the whole run loop (case file → particle front end → the
// one integrator → observers): the energy balance through failure stays under 1% of the maximum
// external work, the indirect tensile strength 2F/(πDt) is printed, and the disc splits along
// the loaded diameter.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "driver/run.hpp"
#include "io/case_spec.hpp"
#include "io/hdf5_file.hpp"

using namespace ldem;

TEST_CASE("the bonded-particle Brazilian disc splits with its energy balance closed",
          "[particles][case][brazilian]") {
  const std::filesystem::path case_file =
      std::filesystem::path(LDEM_SOURCE_DIR) / "cases/07_brazilian_particles/case.toml";
  const CaseSpec spec = parse_case_file(case_file);
  RunOptions opt;
  opt.out_dir = std::filesystem::temp_directory_path() / "ldem_brazilian_particles";
  std::filesystem::remove_all(opt.out_dir);
  opt.progress = false;
  opt.plots = false;
  {
    std::ifstream in(case_file);
    std::stringstream ss;
    ss << in.rdbuf();
    opt.case_text = ss.str();
  }
  REQUIRE(run_case(spec, opt) == RunStatus::completed);

  nlohmann::json summary;
  std::ifstream(opt.out_dir / "summary.json") >> summary;
  const double balance = summary["energy"]["max_relative_balance_error"].get<double>();

  // Peak platen force from reactions.csv (wall_top_force, the column after time).
  std::ifstream rc(opt.out_dir / "reactions.csv");
  std::string line;
  std::getline(rc, line);
  REQUIRE(line.rfind("time,wall_top_force,", 0) == 0);
  double peak = 0.0;
  while (std::getline(rc, line)) {
    const auto comma = line.find(',');
    peak = std::max(peak, std::stod(line.substr(comma + 1)));
  }
  const double diameter = 0.02, thickness = 0.01;
  const double strength = 2.0 * peak / (std::numbers::pi * diameter * thickness);

  // Broken bonds at the end, by the position of their midpoints.
  h5::File f = h5::File::open(opt.out_dir / "results.h5", h5::File::Mode::read_only);
  const auto ends = f.read<std::uint32_t>("/bars/connectivity");
  const auto xyz = f.read<double>("/geometry/reference_position");
  const auto ultimate = f.read<double>("/bars/ultimate_strain");
  std::vector<hsize_t> dims;
  const auto max_strain = f.read<double>("/snapshots/max_strain", &dims);
  const std::size_t bars = ultimate.size(), last = (dims[0] - 1) * bars;
  std::size_t broken = 0, near_diameter = 0;
  int central_bands_cut = 0;  // of the 4 bands of D/8 in |y| < D/4, those with a break at x ≈ 0
  bool band[4] = {false, false, false, false};
  for (std::size_t b = 0; b < bars; ++b) {
    if (max_strain[last + b] < ultimate[b]) continue;
    ++broken;
    const double mx = 0.5 * (xyz[3 * ends[2 * b]] + xyz[3 * ends[2 * b + 1]]);
    const double my = 0.5 * (xyz[3 * ends[2 * b] + 1] + xyz[3 * ends[2 * b + 1] + 1]);
    const bool near = std::abs(mx) < 0.1 * diameter;
    near_diameter += near ? 1 : 0;
    const double k = std::floor((my + 0.25 * diameter) / (0.125 * diameter));
    if (near && k >= 0.0 && k < 4.0) band[static_cast<int>(k)] = true;
  }
  for (bool cut : band) central_bands_cut += cut ? 1 : 0;
  const double share = static_cast<double>(near_diameter) / static_cast<double>(broken);
  std::printf(
      "Brazilian disc (bonded particles, D = 20 mm, t = 10 mm): %d particles, %d bonds; peak "
      "platen force %.1f N, tensile strength 2F/(pi D t) = %.3f MPa (bond strength 10 MPa); "
      "%zu broken bonds, %.0f%% within D/10 of the loaded diameter (a band holding ~25%% of the "
      "disc), %d of 4 central bands cut; max |balance error| %.3f%% of max external work\n",
      summary["particles"]["count"].get<int>(), summary["particles"]["bonds"].get<int>(), peak,
      strength / 1e6, broken, 100.0 * share, central_bands_cut, 100.0 * balance);
  // The standard for the ledger through fracture.
  CHECK(balance < 0.01);
  // Split along the loaded diameter: broken bonds gather in the band |x| < D/10 (its share of
  // the disc's area is 2·0.1·D·D·(≈1)/(π D²/4) ≈ 25%, so a uniform scatter would put ~25% there),
  // and every band of D/8 across the centre has a break in it.
  CHECK(broken > 50);
  CHECK(share > 0.5);
  CHECK(central_bands_cut == 4);
  // The strength is of the order of the bond strength (bonded-particle Brazilian tests give
  // 0.3–1 × σ_bond depending on λ and the packing; this guards against a unit slip).
  CHECK(strength > 2e6);
  CHECK(strength < 15e6);
}
