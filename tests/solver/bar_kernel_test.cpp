// The bar loop with implicit connectivity (solver/bar_runs.hpp), scalar and in lanes
// (solver/bar_lanes.hpp, at the lane width of LDEM_LANES), against the reference loop over the
// network's columns: the same network, loads and steps through fracture give the same state
// and the same ledger bit for bit, for a regular block with a notch, a cut-out and a mirror plane,
// with and without compressive failure, and for a jittered network whose bars form no runs.
#include <catch2/catch.hpp>
#include <cstring>

#include "../../solver/bar_runs.hpp"
#include "../../solver/simulation.hpp"
#include "../test_models.hpp"

using namespace ldem;

namespace {

using Kernel = SolverSettings::BarKernel;

PrescribedMotion pull(const LatticeModel& m, const std::string& face, double v) {
  PrescribedMotion pm;
  pm.name = face;
  pm.nodes = m.node_sets.at(face);
  pm.component = 0;
  pm.value = v;
  pm.ramp_time = 2e-7;
  return pm;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Runs `steps` steps of `model` (pulled apart along x at ±v, the ledger every 10 steps) with the
// given kernel and thread count; returns the simulation.
std::unique_ptr<Simulation> run(const LatticeModel& model, Kernel kernel, int threads, double v,
                                int steps) {
  SolverSettings s;
  s.damping = 0.0;
  s.bar_kernel = kernel;
  std::vector<PrescribedMotion> motions = {pull(model, "x_min", -v), pull(model, "x_max", v)};
  for (const PrescribedMotion& pm : test::mirror_motions(model))
    if (pm.component != 0) motions.push_back(pm);
  auto sim = std::make_unique<Simulation>(model.network, s, motions, std::vector<AppliedForce>{},
                                          std::vector<Probe>{}, threads);
  for (int k = 0; k < steps; ++k) REQUIRE(sim->step(k % 10 == 0));
  sim->measure();
  return sim;
}

void require_same(const Simulation& a, const Simulation& b) {
  const State& p = a.state();
  const State& q = b.state();
  CHECK(p.step == q.step);
  for (auto col : {&State::x, &State::y, &State::z, &State::vx, &State::vy, &State::vz,
                   &State::max_strain, &State::min_strain, &State::bar_force, &State::bar_length,
                   &State::slab_work, &State::break_time, &State::boundary_force}) {
    CHECK(same_bits(p.*col, q.*col));
  }
  const EnergyLedger& l = a.last_ledger();
  const EnergyLedger& m = b.last_ledger();
  CHECK(same_bits(l.elastic, m.elastic));
  CHECK(same_bits(l.fracture, m.fracture));
  CHECK(same_bits(l.fracture_law, m.fracture_law));
  CHECK(same_bits(l.kinetic, m.kinetic));
  CHECK(same_bits(l.external_work, m.external_work));
  for (int d = 0; d < 3; ++d) CHECK(same_bits(a.nodal_force(d), b.nodal_force(d)));
}

// A 12 × 4 × 10 block with a notch from the y_min face, a cylindrical hole and a mirror plane at
// z_min: regular runs of up to 10 modules along z in the bulk (longer than the 8 lanes of
// AVX-512, so that every lane width takes blocks of them), shortened at the faces, the hole and
// the notch.
LatticeModel notched_block(const MaterialSpec& mat, double jitter = 0.0) {
  LatticeSpec spec = test::box(12, 4, 10);
  const double lc = spec.spacing;
  NotchSpec notch;
  notch.from = {6.3 * lc, -lc};
  notch.to = {6.3 * lc, 1.6 * lc};
  spec.notches.push_back(notch);
  CutoutSpec hole;
  hole.shape = CutoutSpec::Shape::cylinder;
  hole.center = {3.0 * lc, 2.5 * lc};
  hole.radius = 0.9 * lc;
  spec.cutouts.push_back(hole);
  spec.symmetry.push_back({2, 0});
  MaterialSpec m = mat;
  m.position_jitter = jitter;
  m.jitter_seed = 7;
  return build_cubic_lattice(spec, m);
}

// Fast enough to break bars at the notch tip within the steps run.
constexpr double kPullSpeed = 20.0;  // [m/s] on each x face
constexpr int kSteps = 400;

}  // namespace

TEST_CASE("bar runs cover a regular block's bars and reproduce its connectivity", "[bar_kernel]") {
  const LatticeModel model = notched_block(test::pmma());
  const Network& net = model.network;
  const BarRuns runs = BarRuns::from(net);
  REQUIRE_FALSE(runs.empty());
  // Every run's bars are the stored ones: nodes and parameter classes.
  std::size_t in_repeated_runs = 0, in_lane_runs = 0, next = 0;
  for (std::size_t s = 0; s < net.bars.slab_count(); ++s) {
    for (std::size_t k = runs.slab_runs[s]; k < runs.slab_runs[s + 1]; ++k) {
      const BarRuns::Run& run = runs.runs[k];
      REQUIRE(run.first_bar == next);
      for (std::uint32_t r = 0; r < run.repeats; ++r) {
        for (std::uint32_t q = 0; q < run.period; ++q) {
          const std::size_t b = next++;
          const BarRuns::Slot& slot = runs.slots[run.first_slot + q];
          REQUIRE(net.bars.node_a[b] == slot.a + static_cast<std::uint32_t>(slot.stride_a) * r);
          REQUIRE(net.bars.node_b[b] == slot.b + static_cast<std::uint32_t>(slot.stride_b) * r);
          const BarRuns::Class& c = runs.classes[runs.class_of[b]];
          REQUIRE(same_bits(c.stiffness, net.bars.stiffness[b]));
          REQUIRE(same_bits(c.peak_strain, net.bars.peak_strain[b]));
          REQUIRE(same_bits(c.ultimate_strain, net.bars.ultimate_strain[b]));
          REQUIRE(same_bits(c.rest_length, net.bars.rest_length[b]));
          REQUIRE(same_bits(c.inverse_rest_length, net.bars.inverse_rest_length[b]));
        }
      }
      if (run.repeats >= 2) in_repeated_runs += run.repeats * run.period;
      if (run.repeats >= 8) in_lane_runs += run.repeats * run.period;
    }
    REQUIRE(next == net.bars.slab_begin[s + 1]);
  }
  // Rows of 10 modules along z, cut short by the faces, the hole and the notch: most bars still
  // repeat their neighbour's motif, and a quarter of them in runs long enough for 8 lanes.
  CHECK(static_cast<double>(in_repeated_runs) > 0.6 * static_cast<double>(next));
  CHECK(static_cast<double>(in_lane_runs) > 0.2 * static_cast<double>(next));
  CHECK(runs.classes.size() < 200);  // uniform material: per kind, weight and rounding of L0
}

TEST_CASE("implicit and reference bar kernels give the same bits through fracture",
          "[bar_kernel]") {
  const LatticeModel model = notched_block(test::pmma());
  const auto ref = run(model, Kernel::reference, 1, kPullSpeed, kSteps);
  // The run breaks bars (beyond the notch's) and unloads some: the damaged branches and the
  // break stamps are exercised, not only the elastic one.
  CHECK(ref->broken_bar_count() > model.notched_bars + 10);
  for (Kernel k : {Kernel::implicit, Kernel::implicit_lanes}) {
    require_same(*ref, *run(model, k, 1, kPullSpeed, kSteps));
  }
  // Two threads take the slabs of a colour in parallel: the same bits again (one run, as two
  // threads cost most on a loaded machine).
  require_same(*ref, *run(model, Kernel::implicit_lanes, 2, kPullSpeed, kSteps));
}

TEST_CASE("implicit and reference bar kernels agree with compressive failure", "[bar_kernel]") {
  MaterialSpec mat = test::pmma();
  mat.law_settings = RochaBilinearLaw::Settings{2.0 / 9.0, 1.0 / 3.0, 2.0, 8.0};
  const LatticeModel model = notched_block(mat);
  const auto ref = run(model, Kernel::reference, 1, kPullSpeed, kSteps);
  CHECK(ref->broken_bar_count() > model.notched_bars + 10);
  for (Kernel k : {Kernel::implicit, Kernel::implicit_lanes}) {
    require_same(*ref, *run(model, k, 1, kPullSpeed, kSteps));
  }
}

TEST_CASE("a jittered network, whose bars form no runs, gives the same bits", "[bar_kernel]") {
  const LatticeModel model = notched_block(test::pmma(), 0.05);
  const BarRuns runs = BarRuns::from(model.network);
  // Every bar's length is its own: as many classes as bars, nearly every run one bar long.
  CHECK(runs.classes.size() > model.network.bars.size() / 2);
  const auto ref = run(model, Kernel::reference, 1, kPullSpeed, 200);
  for (Kernel k : {Kernel::implicit, Kernel::implicit_lanes}) {
    require_same(*ref, *run(model, k, 1, kPullSpeed, 200));
  }
}
