// DIR/broken_bars.csv: the crack history bar by bar, one row per bar broken during the run
// (those a notch cut are left out, as in fracture.csv), in the order they broke.  Written at the
// end of a run that did not blow up, from the bars' stored break times and history variables, so
// nothing is added to the time-step loop.  Columns (docs/results_format.md):
//
//   break_time          s   t_n of the step at which the bar was first seen broken
//                           (quasi-static: the pseudo-time control/final_control)
//   bar                     index of the bar in results.h5 /bars (0-based)
//   kind                    /bars/kind: 0 edge, 1 centre, 2 diagonal, 3 bond, 4 mirror
//   x, y, z             m   midpoint of the bar in the reference configuration (a mirror bar:
//                           from its node to the symmetry plane)
//   fracture_area       m²  A_f, the crack area the bar stands for
//   dissipated_energy   J   what the bar's law dissipated (the network's registered law,
//                           dissipated_energy of the bar's ε_max, and ε_min where bars crush):
//                           ½·EA·ε_p·ε_r·L0 for a bar broken in tension under Rocha's linear
//                           softening, the bar's G_f·A_f under any registered law
//
// Σ dissipated_energy is the part of the ledger's fracture_law spent in broken bars; the rest is
// in bars softened but not broken (the process zone).
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <numeric>

#include "../../constitutive/law_registry.hpp"
#include "../../io/output_error.hpp"
#include "../observer.hpp"

namespace ldem {
namespace {

class BrokenBarsCsv final : public Observer {
 public:
  void on_start(RunContext& ctx) override {
    // Written at the end: one left by an earlier run in this folder would be taken for this
    // run's if this one stops early (only in a folder a run wrote, as
    // remove_files_of_an_earlier_run).
    std::error_code ec;
    if (std::filesystem::exists(ctx.dir / "summary.json", ec)) {
      std::filesystem::remove(ctx.dir / "broken_bars.csv", ec);
    }
  }

  void on_finish(RunContext& ctx) override {
    if (ctx.status == RunStatus::blowup) return;
    const Network& net = ctx.model.network();
    const Bars& bars = net.bars;
    const State& st = ctx.stepper.state();
    std::vector<std::size_t> broken;
    for (std::size_t b = 0; b < bars.size(); ++b) {
      const bool notch = net.initial_max_strain[b] >= bars.ultimate_strain[b];
      if (!notch && st.max_strain[b] >= bars.ultimate_strain[b]) broken.push_back(b);
    }
    std::stable_sort(broken.begin(), broken.end(), [&](std::size_t a, std::size_t b) {
      return st.break_time[a] < st.break_time[b];
    });

    const std::filesystem::path file = ctx.dir / "broken_bars.csv";
    errno = 0;
    std::FILE* f = std::fopen(file.c_str(), "w");
    if (f == nullptr) throw OutputError(file.string() + ": cannot write: " + std::strerror(errno));
    std::fprintf(f, "break_time,bar,kind,x,y,z,fracture_area,dissipated_energy\n");
    const std::size_t first_mirror = net.first_mirror_bar();
    // The network's law, chosen once for the whole table (constitutive/law_registry.hpp).
    visit_bar_law(bars.law_settings, [&](const auto& kernel) {
      for (std::size_t b : broken) {
        const std::uint32_t i = bars.node_a[b], j = bars.node_b[b];
        double mid[3] = {0.5 * (net.nodes.x[i] + net.nodes.x[j]),
                         0.5 * (net.nodes.y[i] + net.nodes.y[j]),
                         0.5 * (net.nodes.z[i] + net.nodes.z[j])};
        if (bars.kind[b] == BarKind::mirror) {
          const std::size_t m = b - first_mirror;
          const int axis = net.mirror_axis[m];
          mid[axis] = 0.5 * (mid[axis] + net.mirror_plane[m]);
        }
        const auto bar = kernel.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
        const BarHistory h{st.max_strain[b], st.min_strain.empty() ? 0.0 : st.min_strain[b]};
        const double dissipated = bar.dissipated_energy(h, bars.rest_length[b]);
        std::fprintf(f, "%.17g,%zu,%d,%.17g,%.17g,%.17g,%.17g,%.17g\n", st.break_time[b], b,
                     static_cast<int>(bars.kind[b]), mid[0], mid[1], mid[2], bars.fracture_area[b],
                     dissipated);
      }
    });
    const bool failed = std::ferror(f) != 0;
    const int err = errno;
    if (std::fclose(f) != 0 || failed) {
      throw OutputError(file.string() + ": cannot write: " + std::strerror(failed ? err : errno));
    }
  }
};

}  // namespace

std::unique_ptr<Observer> broken_bars_csv(const RunContext& ctx) {
  (void)ctx;
  return std::make_unique<BrokenBarsCsv>();
}

}  // namespace ldem
