// The virial stress of each particle and the stress criterion of the GranOO refractory study
// (particles/particle_stress.hpp): principal values; a stretched bonded rectangle at rest, whose
// particle stresses average to the applied stress; a rigid rotation, which gives none; the
// criterion breaks exactly the bonds of the particles past a limit, keeps the energy balance
// through failure and is bit-identical for 1 and 2 threads; bad case keys are named.
#include "particles/particle_stress.hpp"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "driver/model.hpp"
#include "driver/run.hpp"
#include "io/case_spec.hpp"
#include "io/hdf5_file.hpp"
#include "solver/simulation.hpp"

using namespace ldem;

namespace {

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// A 2D rectangle W × H = 5 × 10 mm (t = 5 mm) of discs R 0.125–0.5 mm with its y_max / y_min
// particles pulled apart by ±u (ramped over 20 µs, then held) and heavy damping (decay time
// 2/D_f = 10 µs): at 80 µs it is at rest.  `failure` is inserted as a [particles.failure] table.
std::string rectangle_case(double u, const std::string& failure, double end_time = 8e-5) {
  const bool stress = !failure.empty();
  return std::string(
             "[case]\nname = \"stress_box\"\n[particles]\ndimension = 2\n"
             "thickness = 0.005\ndensity = 2500.0\n"
             "region = { kind = \"box\", min = [-0.0025, -0.005, 0.0], max = [0.0025, "
             "0.005, 0.0] }\nradius = [1.25e-4, 5.0e-4]\nseed = 3\n"
             "[particles.bond]\nyoung_modulus = 30e9\npoisson_ratio = 0.2\n"
             "radius_factor = 0.8\n") +
         (stress ? "" : "tensile_strength = 1e9\nfracture_energy = 1e6\n") +
         (stress ? "[particles.failure]\n" + failure + "\n" : std::string()) +
         "[particles.contact]\nfriction = 0.3\n"
         "[[boundary]]\nnodes = \"y_max\"\ncomponent = \"y\"\ndisplacement = " +
         num(u) +
         "\nramp_time = 2e-5\n[[boundary]]\nnodes = \"y_min\"\ncomponent = \"y\"\n"
         "displacement = " +
         num(-u) + "\nramp_time = 2e-5\n[solver]\nend_time = " + num(end_time) +
         "\ndamping = 2e5\n";
}

struct Stressed {
  double sum_yy = 0, sum_xx = 0, sum_xy = 0, volume = 0, love_yy = 0, force = 0;
  double top_y = 0, bottom_y = 0, max_abs = 0;
};

// Σ V_i σ_i, Σ V_i, and the first moment Σ x_i ⊗ R_i of the grip reactions, at the current state.
Stressed measure_stress(Simulation& sim, const Model& model) {
  bonded_particles(sim)->request_particle_stress(true);
  sim.measure();
  const std::vector<double>& s = bonded_particles(sim)->particle_stress();
  const BondedParticleSpec& rm = model.rotational;
  const State& st = sim.state();
  Stressed out;
  for (std::size_t i = 0; i < rm.radius.size(); ++i) {
    const double v =
        std::numbers::pi * rm.radius[i] * rm.radius[i] * rm.thickness / rm.stress_solid_fraction;
    out.sum_xx += v * s[6 * i];
    out.sum_yy += v * s[6 * i + 1];
    out.sum_xy += v * s[6 * i + 5];
    out.volume += v;
    for (int k = 0; k < 6; ++k) out.max_abs = std::max(out.max_abs, std::abs(s[6 * i + k]));
  }
  // boundary_force: the reactions of every node of every motion, in order (state.hpp).
  std::size_t k = 0;
  for (std::size_t m = 0; m < model.motions.size(); ++m) {
    double ysum = 0.0;
    for (std::uint32_t node : model.motions[m].nodes) {
      out.love_yy += st.y[node] * st.boundary_force[k];
      ysum += st.y[node];
      ++k;
    }
    const double ymean = ysum / static_cast<double>(model.motions[m].nodes.size());
    (m == 0 ? out.top_y : out.bottom_y) = ymean;
  }
  if (!sim.last_reading().reaction.empty()) out.force = sim.last_reading().reaction[0];
  return out;
}

}  // namespace

TEST_CASE("principal stresses of a rotated tensor are its eigenvalues", "[particles][stress]") {
  // R diag(3, 1, −2) Rᵀ with R a rotation by 0.4 rad about (1, 2, 2)/3.
  const double a = 0.4, c = std::cos(a), s = std::sin(a);
  const double n[3] = {1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0};
  double r[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      r[i][j] = (i == j ? c : 0.0) + (1 - c) * n[i] * n[j];
    }
  }
  r[0][1] -= s * n[2];
  r[1][0] += s * n[2];
  r[0][2] += s * n[1];
  r[2][0] -= s * n[1];
  r[1][2] -= s * n[0];
  r[2][1] += s * n[0];
  const double d[3] = {3.0, 1.0, -2.0};
  double m[3][3] = {};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) m[i][j] += r[i][k] * d[k] * r[j][k];
    }
  }
  const double voigt[6] = {m[0][0], m[1][1], m[2][2], m[1][2], m[2][0], m[0][1]};
  const auto p = principal_stresses(voigt);
  // Round-off of the closed form: a few ulp of the largest eigenvalue.
  CHECK(p[0] == Approx(3.0).margin(1e-13));
  CHECK(p[1] == Approx(1.0).margin(1e-13));
  CHECK(p[2] == Approx(-2.0).margin(1e-13));
  const double iso[6] = {5.0, 5.0, 5.0, 0.0, 0.0, 0.0};
  CHECK(principal_stresses(iso)[0] == 5.0);
  StressCriterion crit{true, 2.5, 1.5};
  CHECK(stress_criterion_fails(crit, voigt));  // σ1 = 3 > 2.5
  crit.tensile_strength = 3.5;
  CHECK(stress_criterion_fails(crit, voigt));  // σ3 = −2 < −1.5
  crit.compressive_strength = 2.5;
  CHECK_FALSE(stress_criterion_fails(crit, voigt));
}

TEST_CASE(
    "the particle stresses of a stretched bonded rectangle at rest average to the applied "
    "stress",
    "[particles][stress]") {
  const double u = 5e-7;  // ε = 2u/H = 1e-4
  const CaseSpec spec = parse_case_text(rectangle_case(u, ""), "<stress_box>");
  const Model model = build_model(spec);
  auto sim = make_simulation(model, 1);
  while (sim->state().time < spec.solver.end_time) REQUIRE(sim->step(false));
  const Stressed s = measure_stress(*sim, model);
  const double width = 0.005, height = 0.01, thickness = 0.005;
  const double applied = s.force / (width * thickness);  // F/A
  const double mean_yy = s.sum_yy / s.volume, mean_xx = s.sum_xx / s.volume;
  // Grip particles pull at their centres, a radius inside the faces: the first moment of the
  // load is F·(ȳ_top − ȳ_bottom), not F·H (particle_stress.hpp, Love–Weber identity).
  const double lever = (s.top_y - s.bottom_y) / height;
  std::printf(
      "stretched rectangle (%zu discs, ε = 1e-4): F/A = %.5g Pa, mean particle σ_yy = %.5g Pa "
      "(ratio %.5f; grip lever (ȳ_top − ȳ_bottom)/H = %.5f), Σ V σ_yy / Σ y R = %.6f, mean "
      "σ_xx / σ_yy = %.2e, Σ V_i / (W H t) = %.6f\n",
      model.rotational.radius.size(), applied, mean_yy, mean_yy / applied, lever,
      s.sum_yy / s.love_yy, mean_xx / mean_yy, s.volume / (width * height * thickness));
  REQUIRE(applied > 1e5);  // E ε ≈ 1 MPa (macro E ≈ 10 GPa here): the specimen is loaded
  // Σ V_i = the region's volume by the definition of φ (round-off of the sums).
  CHECK(s.volume / (width * height * thickness) == Approx(1.0).epsilon(1e-9));
  // At rest the Love–Weber identity is exact: what is left is the inertia of a specimen damped
  // for 6 decay times after the ramp (e^-6 ≈ 0.25% of the ramp's dynamic part, which is itself
  // small): 0.5% bounds it.
  CHECK(s.sum_yy / s.love_yy == Approx(1.0).epsilon(5e-3));
  // The sides are free: no x load, so the mean σ_xx vanishes up to the same inertia.
  CHECK(std::abs(mean_xx) < 5e-3 * mean_yy);
  // And the macroscopic stress F/A itself within the boundary layer: the grips pull at particle
  // centres at most R_max inside each face, so the lever of the load is between H − 4 R_max
  // and H (the unweighted mean lever is printed: the reactions differ from particle to particle).
  CHECK(mean_yy / applied > 1.0 - 4.0 * 5e-4 / height);
  CHECK(mean_yy / applied < 1.0);
}

TEST_CASE("a rigid rotation gives no particle stress", "[particles][stress]") {
  const CaseSpec spec = parse_case_text(rectangle_case(0.0, ""), "<stress_box>");
  const Model model = build_model(spec);
  Model free = model;
  free.motions.clear();  // no grips: the rotated specimen is free
  auto sim = make_simulation(free, 1);
  State s = sim->state();
  const double angle = 0.7, c = std::cos(angle), sn = std::sin(angle);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const double x = s.x[i] + 0.02, y = s.y[i] - 0.01;  // about a point outside the specimen
    s.x[i] = c * x - sn * y;
    s.y[i] = sn * x + c * y;
    s.qw[i] = std::cos(0.5 * angle);
    s.qz[i] = std::sin(0.5 * angle);
  }
  sim->load_state(s);
  const Stressed st = measure_stress(*sim, free);
  // A 1e-12 strain would give E·1e-12 = 0.03 Pa; round-off of 0.7 rad rotations is ~1e-16.
  std::printf("rigid rotation by 0.7 rad: max |σ| over particles and components = %.3g Pa\n",
              st.max_abs);
  CHECK(st.max_abs < 30e9 * 1e-12);
}

TEST_CASE("the stress criterion breaks exactly the bonds of particles past a limit",
          "[particles][stress]") {
  // Load elastically (limits far away), then lower σ_t to the median of the particles' σ1.
  const double u = 5e-7;
  const std::string far =
      "criterion = \"stress\"\ntensile_strength = 1e12\ncompressive_strength "
      "= 1e12";
  const CaseSpec spec = parse_case_text(rectangle_case(u, far), "<stress_box>");
  const Model model = build_model(spec);
  auto sim = make_simulation(model, 1);
  while (sim->state().time < spec.solver.end_time) REQUIRE(sim->step(false));
  REQUIRE(sim->broken_bar_count() == 0);
  sim->measure();
  const std::vector<double> stress = bonded_particles(*sim)->particle_stress();
  const std::size_t n = model.rotational.radius.size();
  std::vector<double> s1(n);
  for (std::size_t i = 0; i < n; ++i) s1[i] = principal_stresses(stress.data() + 6 * i)[0];
  std::vector<double> sorted = s1;
  std::sort(sorted.begin(), sorted.end());
  const double limit = sorted[n / 2];
  Model lowered = model;
  lowered.rotational.failure.tensile_strength = limit;
  auto sim2 = make_simulation(lowered, 1);
  sim2->load_state(sim->state());
  REQUIRE(sim2->step(true));
  const Network& net = lowered.network();
  std::size_t expected = 0;
  for (std::size_t b = 0; b < net.bars.size(); ++b) {
    const bool fails = s1[net.bars.node_a[b]] > limit || s1[net.bars.node_b[b]] > limit;
    expected += fails ? 1 : 0;
    CHECK((sim2->state().max_strain[b] >= net.bars.ultimate_strain[b]) == fails);
  }
  std::printf("criterion at the median σ1 = %.4g Pa: %zu of %zu bonds broken in one step\n", limit,
              sim2->broken_bar_count(), net.bars.size());
  CHECK(expected > 0);
  CHECK(bonded_particles(*sim2)->stress_broken_bonds() == expected);
}

TEST_CASE(
    "a rectangle pulled apart under the stress criterion keeps its energy balance and is "
    "bit-identical for 1 and 2 threads",
    "[particles][stress][threads][slow]") {
  // Velocity-driven tension (ε̇ = 20 /s after a 20 µs ramp) to ε = 1e-3: past the peak, which
  // comes at ε ≈ 4e-4 (grip stress ≈ 3.6 MPa at a macro E ≈ 9.5 GPa; the particles' σ1 reaches
  // σ_t = 20 MPa first where force chains concentrate it).
  const std::string crit =
      "criterion = \"stress\"\ntensile_strength = 20e6\ncompressive_strength = 200e6";
  std::vector<std::string> sets = {"boundary[0].velocity=0.1", "boundary[1].velocity=-0.1",
                                   "solver.end_time=6e-5", "solver.damping=2e4"};
  std::string text = rectangle_case(0.0, crit);
  // Velocity instead of displacement: replace the two "displacement = " lines.
  for (int k = 0; k < 2; ++k) {
    const auto at = text.find("displacement = ");
    const auto eol = text.find('\n', at);
    text.replace(at, eol - at, "velocity = 0.0");
  }
  const CaseSpec spec = parse_case_text(text, "<stress_pull>", sets);
  const Model model = build_model(spec);
  auto one = make_simulation(model, 1);
  auto two = make_simulation(model, 2);
  double worst = 0.0, peak = 0.0;
  while (one->state().time < spec.solver.end_time) {
    REQUIRE(one->step(true));
    REQUIRE(two->step(false));
    worst = std::max(worst, one->last_ledger().relative_balance_error());
    peak = std::max(peak, one->last_reading().reaction[0]);
  }
  const EnergyLedger& e = one->last_ledger();
  std::printf(
      "stress-criterion pull: %zu of %zu bonds broken, peak grip force %.4g N, fracture "
      "%.4g J of W = %.4g J, max balance error %.3g%% of max W\n",
      one->broken_bar_count(), model.network().bars.size(), peak, e.fracture, e.external_work,
      100.0 * worst);
  CHECK(one->broken_bar_count() > 0);
  CHECK(e.fracture > 0.0);
  CHECK(worst < 0.01);  // the ledger's bound for particle runs, 1 % of max W
  CHECK(one->state().x == two->state().x);
  CHECK(one->state().y == two->state().y);
  CHECK(one->state().max_strain == two->state().max_strain);
  CHECK(one->state().break_time == two->state().break_time);
}

TEST_CASE("case keys of the stress criterion are checked", "[particles][stress][case]") {
  const auto bad = [](const std::string& failure, bool bond_strength) {
    std::string text = rectangle_case(0.0, failure);
    if (bond_strength) {
      text.replace(text.find("radius_factor = 0.8\n"), 20,
                   "radius_factor = 0.8\ntensile_strength = 1e7\n");
    }
    return text;
  };
  CHECK_THROWS_WITH(parse_case_text(bad("criterion = \"stress\"\ntensile_strength = 1e7\n"
                                        "compressive_strength = 1e8",
                                        true),
                                    "<c>"),
                    Catch::Contains("particles.bond.tensile_strength"));
  CHECK_THROWS_WITH(
      parse_case_text(bad("criterion = \"stress\"\ntensile_strength = 1e7", false), "<c>"),
      Catch::Contains("particles.failure.compressive_strength"));
  CHECK_THROWS_WITH(
      parse_case_text(bad("criterion = \"stress\"\ntensile_strength = -1\ncompressive_strength "
                          "= 1e8",
                          false),
                      "<c>"),
      Catch::Contains("particles.failure.tensile_strength"));
  CHECK_THROWS_WITH(parse_case_text(bad("criterion = \"rankine\"", false), "<c>"),
                    Catch::Contains("particles.failure.criterion"));
}

TEST_CASE("particle runs write the virial stress to results.h5 and results.xdmf",
          "[particles][stress][output]") {
  const std::string text = rectangle_case(5e-7, "", 4e-6);
  const CaseSpec spec = parse_case_text(text, "<stress_box>");
  RunOptions opt;
  opt.out_dir = std::filesystem::temp_directory_path() / "ldem_particle_stress_output";
  std::filesystem::remove_all(opt.out_dir);
  opt.progress = false;
  opt.plots = false;
  opt.case_text = text;
  REQUIRE(run_case(spec, opt) == RunStatus::completed);
  h5::File f = h5::File::open(opt.out_dir / "results.h5", h5::File::Mode::read_only);
  std::vector<hsize_t> dims;
  const auto stress = f.read<double>("/snapshots/stress", &dims);
  const auto radius = f.read<double>("/geometry/radius");
  REQUIRE(dims.size() == 3);
  CHECK(dims[1] == radius.size());
  CHECK(dims[2] == 6);
  CHECK(dims[0] == f.read<double>("/snapshots/time").size());
  // The last snapshot is loaded in y (the grips pull): its yy column (Tensor6 index 3) dominates.
  double yy = 0.0, xx = 0.0;
  const std::size_t last = (dims[0] - 1) * dims[1] * 6;
  for (std::size_t i = 0; i < dims[1]; ++i) {
    yy += stress[last + 6 * i + 3];
    xx += stress[last + 6 * i];
  }
  CHECK(yy > 0.0);
  CHECK(std::abs(xx) < yy);
  std::ifstream x(opt.out_dir / "results.xdmf");
  std::stringstream ss;
  ss << x.rdbuf();
  CHECK(ss.str().find("Name=\"stress\" AttributeType=\"Tensor6\"") != std::string::npos);
}
