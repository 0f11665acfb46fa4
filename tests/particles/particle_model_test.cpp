// A bonded packing as the ldem network (particles/particle_model.hpp), packings on disk
// (particles/packing_csv.hpp), and the existing translational solver running a bonded packing
// with central bonds to failure with its energy ledger closed.
#include "particles/particle_model.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <numeric>

#include "particles/neighbours.hpp"
#include "particles/packing_csv.hpp"
#include "solver/simulation.hpp"

using namespace ldem;

namespace {

ParticleMaterial concrete(double thickness) {
  ParticleMaterial m;
  m.density = 2400.0;
  m.bond.young_modulus = 30e9;
  m.bond.poisson_ratio = 0.2;
  m.bond.radius_factor = 0.8;
  m.bond.tensile_strength = 10e6;
  m.bond.fracture_energy = 50.0;
  m.bond.thickness = thickness;
  return m;
}

PackingSpec spec(double r_min, double r_max, std::uint64_t seed) {
  PackingSpec s;
  s.min_radius = r_min;
  s.max_radius = r_max;
  s.seed = seed;
  return s;
}

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "ldem_particles_test";
  std::filesystem::create_directories(dir);
  return dir / name;
}

void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

}  // namespace

TEST_CASE("bonds are exactly the tangencies the generator made", "[particles][bonds]") {
  const Region region = box_region({0, 0, 0}, {8e-3, 8e-3, 8e-3});
  const Packing p = generate_packing(region, spec(0.25e-3, 1e-3, 9));
  // Fitted neighbours sit 1e-12·r apart; the next gaps are far larger, so the bond set does not
  // depend on the tolerance anywhere between 1e-9 and 1e-4 (counted here, not assumed).
  const std::size_t at_1e9 = find_close_pairs(p, 1e-9).size();
  const std::size_t at_1e6 = find_close_pairs(p, 1e-6).size();
  const std::size_t at_1e4 = find_close_pairs(p, 1e-4).size();
  const std::size_t at_1e2 = find_close_pairs(p, 1e-2).size();
  std::printf(
      "bond count vs gap tolerance (8 R_max cube, %zu particles): 1e-9: %zu, 1e-6: %zu, "
      "1e-4: %zu, 1e-2: %zu\n",
      p.size(), at_1e9, at_1e6, at_1e4, at_1e2);
  CHECK(at_1e9 == at_1e6);
  CHECK(at_1e4 == at_1e6);
  CHECK(at_1e2 >= at_1e4);
}

TEST_CASE("a bonded packing becomes a network of bond bars with the particles' masses",
          "[particles][bonds]") {
  for (const int dim : {2, 3}) {
    const Region region =
        dim == 3 ? box_region({0, 0, 0}, {8e-3, 8e-3, 8e-3}) : rectangle_region(0, 0, 30e-3, 20e-3);
    const Packing p = generate_packing(region, spec(0.25e-3, 1e-3, 21));
    const double thickness = 1e-3;
    const ParticleMaterial mat = concrete(thickness);
    const ParticleModel m = build_particle_model(p, mat);
    const Network& net = m.network;
    INFO("dimension " << dim);
    REQUIRE(net.nodes.size() == p.size());
    const auto pairs = find_close_pairs(p, mat.bond_gap_tolerance);
    REQUIRE(net.bars.size() == pairs.size());
    REQUIRE(net.bars.slab_count() >= 1);  // arrange_slabs ran (and checked its colouring)
    double mass = 0.0, solid = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      mass += net.nodes.mass[i];
      solid += dim == 3 ? 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius[i], 3)
                        : std::numbers::pi * p.radius[i] * p.radius[i] * thickness;
      const double expected_inertia =
          (dim == 3 ? 0.4 : 0.5) * net.nodes.mass[i] * p.radius[i] * p.radius[i];
      CHECK(m.moment_of_inertia[i] == Approx(expected_inertia).epsilon(1e-14));
    }
    CHECK(mass == Approx(2400.0 * solid).epsilon(1e-12));
    REQUIRE(m.bond_radius.size() == net.bars.size());
    double work_sum = 0.0, area_sum = 0.0;
    for (std::size_t b = 0; b < net.bars.size(); ++b) {
      const std::uint32_t i = net.bars.node_a[b], j = net.bars.node_b[b];
      const double rmin = std::min(p.radius[i], p.radius[j]);
      CHECK(net.bars.kind[b] == BarKind::bond);
      // Rest length = centre distance = r_i + r_j within the bond tolerance.
      CHECK(std::abs(net.bars.rest_length[b] - (p.radius[i] + p.radius[j])) <= 1e-6 * rmin);
      CHECK(m.bond_radius[b] == Approx(0.8 * rmin).epsilon(1e-14));
      const double area = dim == 3 ? std::numbers::pi * m.bond_radius[b] * m.bond_radius[b]
                                   : 2.0 * m.bond_radius[b] * thickness;
      CHECK(net.bars.stiffness[b] == Approx(30e9 * area).epsilon(1e-14));
      CHECK(net.bars.fracture_area[b] == Approx(area).epsilon(1e-14));
      work_sum += net.bars.law(b).fracture_work(net.bars.rest_length[b]);
      area_sum += area;
      // The side structure and the bar agree on the full law.
      const ParallelBond law = m.bond(b);
      CHECK(law.normal.stiffness == net.bars.stiffness[b]);
      CHECK(law.bending_stiffness > 0.0);
    }
    // Each bond's fracture work is G_f times its area: the whole specimen's is G_f·ΣA_b.
    CHECK(work_sum == Approx(50.0 * area_sum).epsilon(1e-12));
    const PackingStats s = packing_stats(p, region, mat.bond_gap_tolerance, 0.0);
    std::printf(
        "%dD bonded packing: %zu particles, %zu bonds, mean coordination %.3f, "
        "%zu unbonded\n",
        dim, p.size(), net.bars.size(),
        2.0 * static_cast<double>(net.bars.size()) / static_cast<double>(p.size()),
        m.unbonded_particles);
    CHECK(s.contacts == net.bars.size());
  }
}

TEST_CASE("bonds that would snap back are refused, all counted in one message",
          "[particles][bonds]") {
  const Packing p =
      generate_packing(box_region({0, 0, 0}, {5e-3, 5e-3, 5e-3}), spec(0.25e-3, 1e-3, 4));
  ParticleMaterial mat = concrete(1.0);
  mat.bond.fracture_energy = 0.05;  // L must be < 2 G_f E/σ_t² = 3e-5 m: every bond fails
  CHECK_THROWS_WITH(build_particle_model(p, mat), Catch::Contains("bonds would snap back"));
}

TEST_CASE("packings round-trip through CSV bit for bit", "[particles][csv]") {
  for (const int dim : {2, 3}) {
    const Region region =
        dim == 3 ? box_region({0, 0, 0}, {4e-3, 4e-3, 4e-3}) : disc_region(0.0, 0.0, 5e-3);
    const Packing p = generate_packing(region, spec(0.25e-3, 1e-3, 17));
    const auto path = scratch("roundtrip_" + std::to_string(dim) + ".csv");
    write_packing_csv(p, path.string());
    const Packing q = read_packing_csv(path.string());
    CHECK(q.dimension == dim);
    REQUIRE(q.size() == p.size());
    bool same = true;
    for (std::size_t i = 0; i < p.size(); ++i) {
      same = same && q.x[i] == p.x[i] && q.y[i] == p.y[i] && q.z[i] == p.z[i] &&
             q.radius[i] == p.radius[i];
    }
    CHECK(same);
  }
}

TEST_CASE("bad CSV input names the file, the line and the column", "[particles][csv]") {
  const auto path = scratch("bad.csv");
  const std::string file = path.string();
  write_text(path, "x,y,r\n0,0,1\n");
  CHECK_THROWS_WITH(read_packing_csv(file),
                    Catch::Contains(file + ":1:") && Catch::Contains("header"));
  write_text(path, "# a comment\nx,y,z,r\n0,0,0,1e-3\n0,abc,0,1e-3\n");
  CHECK_THROWS_WITH(read_packing_csv(file), Catch::Contains(file + ":4:") &&
                                                Catch::Contains("column 2 (y)") &&
                                                Catch::Contains("abc"));
  write_text(path, "x,y,z,r\n0,0,0,-1e-3\n");
  CHECK_THROWS_WITH(read_packing_csv(file),
                    Catch::Contains(file + ":2:") && Catch::Contains("column 4 (r)"));
  write_text(path, "x,y,z,r\n0,0,0\n");
  CHECK_THROWS_WITH(read_packing_csv(file),
                    Catch::Contains(file + ":2:") && Catch::Contains("expected 4 columns"));
  write_text(path, "# dimension = 2\nx,y,z,r\n0,0,1e-3,1e-3\n");
  CHECK_THROWS_WITH(read_packing_csv(file), Catch::Contains("column 3 (z)"));
  CHECK_THROWS_WITH(read_packing_csv(scratch("missing.csv").string()),
                    Catch::Contains("cannot open"));
}

TEST_CASE("the translational solver runs a bonded 2D packing in tension to failure",
          "[particles][bonds][solver]") {
  // A 30 × 15 mm plate of discs (1:4), bonds only (central, normal part of the parallel bond):
  // the grip of particles touching the bottom wall is held, the top one pulled at 0.5 m/s.
  const double width = 30e-3, height = 15e-3;
  const Region region = rectangle_region(0, 0, width, height);
  const Packing p = generate_packing(region, spec(0.25e-3, 1e-3, 31));
  const ParticleModel m = build_particle_model(p, concrete(1e-3));
  std::vector<std::uint32_t> bottom, top;
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    // Touching a wall: the generator leaves tangent objects 1e-12·r apart.
    if (p.y[i] - p.radius[i] <= 1e-9 * p.radius[i]) bottom.push_back(i);
    if (height - (p.y[i] + p.radius[i]) <= 1e-9 * p.radius[i]) top.push_back(i);
  }
  REQUIRE(bottom.size() > 5);
  REQUIRE(top.size() > 5);
  std::vector<PrescribedMotion> motions;
  for (int c = 0; c < 2; ++c) {
    motions.push_back({"bottom", bottom, c, PrescribedMotion::Kind::velocity, 0.0, 0.0});
  }
  motions.push_back({"top_x", top, 0, PrescribedMotion::Kind::velocity, 0.0, 0.0});
  motions.push_back({"top_y", top, 1, PrescribedMotion::Kind::velocity, 0.5, 0.0});
  SolverSettings settings;
  settings.fixed_component = {false, false, true};  // plane problem
  settings.safety = 0.5;
  Simulation sim(m.network, settings, motions, {}, {}, 1);
  // Strain to the bond peak over the height is ~ε_p = 3.3e-4, i.e. 5 µm of grip travel = 1e-5 s;
  // run to 1.5e-4 s (15× that) so the plate cracks through.
  const auto steps = static_cast<int>(std::ceil(1.5e-4 / sim.dt()));
  double worst = 0.0, max_work = 0.0, peak_pull = 0.0;
  for (int s = 0; s < steps; ++s) {
    REQUIRE(sim.step(true));
    worst = std::max(worst, sim.last_ledger().relative_balance_error());
    peak_pull = std::max(peak_pull, std::abs(sim.last_reading().reaction[3]));
    max_work = std::max(max_work, sim.last_ledger().max_external_work);
  }
  sim.measure();
  const EnergyLedger& l = sim.last_ledger();
  std::printf(
      "bonded 2D plate, %zu particles, %zu bonds: %d steps of %.3g s, %zu broken bonds, "
      "fracture (law) %.4g J, max |balance error| %.3g%% of max external work %.4g J\n",
      p.size(), m.network.bars.size(), steps, sim.dt(), sim.broken_bar_count(), l.fracture_law,
      100.0 * worst, max_work);
  const double final_pull = std::abs(sim.last_reading().reaction[3]);
  std::printf("  grip force: peak %.4g N, at the end %.3g N\n", peak_pull, final_pull);
  CHECK(sim.broken_bar_count() > 0);
  // Cracked through: the pulled grip carries (almost) nothing at the end (what is left is the
  // inertia of the loose particles next to it).
  CHECK(final_pull < 0.05 * peak_pull);
  CHECK(l.fracture_law > 0.0);
  // The ledger's own standard on the lattice (README: 0.028% through fracture); the issue asks
  // for under 1% through fracture and fragmentation.
  CHECK(worst < 0.01);
}
