// broken_bars.csv (driver/outputs/broken_bars_csv.cpp) against the run's own other outputs: one
// row per bar broken during the run, as many as the fracture analysis counts, their areas summing
// to its fractured area, their break times those of results.h5, and their dissipation closing
// the ledger's law dissipation with the bars softened but not broken.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "app_test_support.hpp"
#include "driver/run.hpp"
#include "io/case_spec.hpp"
#include "io/hdf5_file.hpp"

using namespace ldem;

namespace {

std::vector<std::vector<double>> read_rows(const std::filesystem::path& file, std::string& header) {
  std::ifstream in(file);
  std::getline(in, header);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

// What Rocha's law with linear softening (cases/05: no kink) dissipated at ε_max = e [J]: the
// envelope's work to e minus what the secant branch stores there (constitutive/rocha_bilinear.hpp),
// ½·EA·ε_p·ε_r·L0 once broken.  Written out here from the law's definition, not called.
double linear_softening_dissipation(double ea, double eps_p, double eps_r, double length,
                                    double e) {
  if (e <= eps_p) return 0.0;
  e = std::min(e, eps_r);
  const double f = ea * eps_p * (eps_r - e) / (eps_r - eps_p);
  const double work = 0.5 * ea * eps_p * eps_p + 0.5 * (ea * eps_p + f) * (e - eps_p);
  return (work - 0.5 * f * e) * length;
}

}  // namespace

TEST_CASE("broken_bars.csv lists every broken bar with the area and energy the run accounts for",
          "[cli][broken_bars]") {
  ldem_test::TempDir tmp;
  const std::filesystem::path case_file =
      std::filesystem::path(LDEM_SOURCE_DIR) / "cases/05_notched_plate/case.toml";
  const CaseSpec spec = parse_case_file(case_file);
  RunOptions opt;
  opt.out_dir = tmp / "run";
  opt.threads = 2;
  opt.progress = false;
  opt.plots = false;
  opt.report = false;
  opt.handle_signals = false;
  opt.case_text = ldem_test::read_text(case_file);
  REQUIRE(run_case(spec, opt) == RunStatus::completed);

  const nlohmann::json s = ldem_test::summary(opt.out_dir);
  std::string header;
  const auto rows = read_rows(opt.out_dir / "broken_bars.csv", header);
  CHECK(header == "break_time,bar,kind,x,y,z,fracture_area,dissipated_energy");
  std::string fracture_header;
  const auto history = read_rows(opt.out_dir / "fracture.csv", fracture_header);
  REQUIRE(!history.empty());

  // As many rows as bars broken during the run (the notch's not counted), as the fracture
  // analysis counts them and as the last record of the crack history does.
  const auto broken = s["fracture"]["broken_bars"].get<std::size_t>();
  REQUIRE(broken > 100);  // the plate cracks: the test compares something
  CHECK(rows.size() == broken);
  CHECK(static_cast<std::size_t>(history.back().back()) == broken);

  h5::File f = h5::File::open(opt.out_dir / "results.h5", h5::File::Mode::read_only);
  const auto ea = f.read<double>("/bars/stiffness");
  const auto eps_p = f.read<double>("/bars/peak_strain");
  const auto eps_r = f.read<double>("/bars/ultimate_strain");
  const auto length = f.read<double>("/bars/rest_length");
  const auto area = f.read<double>("/bars/fracture_area");
  const auto kind = f.read<std::uint8_t>("/bars/kind");
  const auto notch = f.read<std::uint8_t>("/bars/initially_broken");
  const auto max_strain = f.read<double>("/state/max_strain");
  const auto break_time = f.read<double>("/state/break_time");

  double area_sum = 0.0, dissipated_sum = 0.0, previous_time = 0.0;
  std::vector<std::uint8_t> listed(ea.size(), 0);
  for (const auto& r : rows) {
    REQUIRE(r.size() == 8);
    const auto b = static_cast<std::size_t>(r[1]);
    REQUIRE(b < ea.size());
    INFO("bar " << b);
    CHECK(listed[b] == 0);  // each bar once
    listed[b] = 1;
    CHECK(notch[b] == 0);
    CHECK(max_strain[b] >= eps_r[b]);
    CHECK(r[0] == break_time[b]);  // the stored break time, bit for bit (%.17g)
    CHECK(r[0] >= previous_time);  // in the order they broke
    CHECK(r[0] > 0.0);
    CHECK(r[0] <= s["time"].get<double>());
    previous_time = r[0];
    CHECK(static_cast<int>(r[2]) == static_cast<int>(kind[b]));
    CHECK(r[6] == area[b]);
    // A broken bar dissipated its whole fracture work ½·EA·ε_p·ε_r·L0; 1e-12 relative is
    // rounding of the two ways of writing it.
    CHECK(r[7] == Approx(0.5 * ea[b] * eps_p[b] * eps_r[b] * length[b]).epsilon(1e-12));
    area_sum += r[6];
    dissipated_sum += r[7];
  }
  // The areas add up to the fractured area of the analysis (summed in another order: 1e-12).
  CHECK(area_sum == Approx(s["fracture"]["fractured_area"].get<double>()).epsilon(1e-12));

  // The ledger's law dissipation is what the broken bars of the file dissipated plus what the
  // bars softened but not broken did.  The summary's ledger is measured at the final positions
  // x_N without a commit, so its history is max(ε_max, ε(x_N)) (solver/simulation.cpp,
  // bar_update): ε(x_N) here from the last snapshot (step N) of results.h5.  Both sides are sums
  // of the same per-bar terms in other orders: 1e-9 relative covers their rounding.
  std::vector<hsize_t> dims;
  const auto u = f.read<double>("/snapshots/displacement", &dims);
  REQUIRE(dims.size() == 3);
  const std::size_t last = (dims[0] - 1) * dims[1] * 3;
  const auto X = f.read<double>("/geometry/reference_position");
  const auto ends = f.read<std::uint32_t>("/bars/connectivity");
  const auto steps = f.read<std::int64_t>("/snapshots/step");
  REQUIRE(steps.back() == s["steps"].get<std::int64_t>());
  double process_zone = 0.0;
  for (std::size_t b = 0; b < ea.size(); ++b) {
    if (notch[b] || listed[b]) continue;
    REQUIRE(kind[b] != 4);  // no mirror bar in cases/05 (their length is to a plane)
    double len2 = 0.0;
    for (int d = 0; d < 3; ++d) {
      const std::size_t a = 3 * ends[2 * b] + static_cast<std::size_t>(d);
      const std::size_t c = 3 * ends[2 * b + 1] + static_cast<std::size_t>(d);
      const double delta = (X[c] + u[last + c]) - (X[a] + u[last + a]);
      len2 += delta * delta;
    }
    const double strain = std::sqrt(len2) / length[b] - 1.0;
    process_zone += linear_softening_dissipation(ea[b], eps_p[b], eps_r[b], length[b],
                                                 std::max(max_strain[b], strain));
  }
  const double fracture_law = s["energy"]["fracture_law"].get<double>();
  CHECK(dissipated_sum + process_zone == Approx(fracture_law).epsilon(1e-9));
  CHECK(dissipated_sum > 0.5 * fracture_law);  // most of it is in the crack, not around it
}
