// Conformance of every registered bar law (constitutive/law_registry.hpp), through the kernels
// the bar loops use: force, energy and state checked together [docs/theory.md §2], on each law's
// own samples.  Nothing here names a law: a law added to the registry is covered as it is.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "constitutive/bar_calibration.hpp"
#include "constitutive/law_registry.hpp"

using ldem::BarHistory;

namespace {

constexpr double kRestLength = 5e-5;  // L0 [m]: the module size of Kosteski et al.

struct Sample {
  std::string law_name;
  std::size_t index;
  ldem::BarLawSample sample;
};

// Every parameter set of every registered law.
std::vector<Sample> every_sample() {
  std::vector<Sample> out;
  for (const auto& info : ldem::law_registry()) {
    const auto samples = ldem::sample_laws(info.name);
    for (std::size_t i = 0; i < samples.size(); ++i) out.push_back({info.name, i, samples[i]});
  }
  return out;
}

std::string describe(const Sample& s) {
  std::ostringstream os;
  os << s.law_name << " sample " << s.index << ": EA = " << s.sample.bar.stiffness
     << " N, eps_p = " << s.sample.bar.peak_strain << ", eps_u = " << s.sample.bar.ultimate_strain;
  return os.str();
}

// f(bar) with the law's bar for the sample, as the bar loops build it.
template <class F>
void with_bar(const Sample& s, F&& f) {
  ldem::visit_bar_law(s.sample.settings, [&](const auto& law) {
    const auto& p = s.sample.bar;
    f(law.at(p.stiffness, p.peak_strain, p.ultimate_strain));
  });
}

// Strain at fraction t of the softening range, ε_p + t·(ε_u − ε_p).
double softening_strain(const ldem::BarParams& p, double t) {
  return p.peak_strain + t * (p.ultimate_strain - p.peak_strain);
}

// A law's own keys all absent: parse gives its defaults.
class NoKeys final : public ldem::MaterialKeys {
 public:
  [[nodiscard]] bool has(std::string_view) const override { return false; }
  [[nodiscard]] double number(std::string_view key, std::string_view) const override {
    fail(key, "is missing");
  }
  [[nodiscard]] std::size_t choice(std::string_view key, const std::vector<std::string_view>&,
                                   std::string_view) const override {
    fail(key, "is missing");
  }
  [[noreturn]] void fail(std::string_view key, std::string_view message) const override {
    throw std::invalid_argument(std::string(key) + " " + std::string(message));
  }
};

}  // namespace

TEST_CASE("law registry lists each law once with its documentation and admissible samples",
          "[constitutive][registry]") {
  const auto& registry = ldem::law_registry();
  REQUIRE(!registry.empty());
  std::set<std::string> names;
  for (const auto& info : registry) {
    INFO("law " << info.name);
    CHECK(names.insert(info.name).second);
    CHECK(!info.summary.empty());
    CHECK(!info.reference.empty());
    CHECK(!info.documentation.empty());
    CHECK(ldem::find_law(info.name) == &info);
    CHECK(ldem::bar_law_name(info.defaults) == info.name);
    // No key of a law is a key of another (the case reader tells which law a key belongs to).
    for (const auto& other : registry) {
      if (&other == &info) continue;
      for (const auto key : info.keys) {
        CHECK(std::find(other.keys.begin(), other.keys.end(), key) == other.keys.end());
      }
    }
    // Every key left out: the law's defaults.
    const auto parsed = ldem::parse_law_settings(info.name, NoKeys{});
    CHECK(parsed.index() == info.defaults.index());
    const auto samples = ldem::sample_laws(info.name);
    CHECK(samples.size() >= 4);
    for (const auto& s : samples) {
      CHECK(ldem::bar_law_name(s.settings) == info.name);
      CHECK(s.bar.stiffness > 0.0);
      CHECK(s.bar.peak_strain > 0.0);
      CHECK(s.bar.ultimate_strain > s.bar.peak_strain);  // no snap-back
    }
  }
  CHECK(ldem::find_law("rocha_bilinear") != nullptr);
  CHECK(ldem::find_law("rocha_bilinea") == nullptr);
  CHECK_THROWS_AS(ldem::sample_laws("no_such_law"), std::invalid_argument);
  CHECK_THROWS_AS(ldem::parse_law_settings("no_such_law", NoKeys{}), std::invalid_argument);
}

TEST_CASE("calibration keeps the bar's fracture work G_f A_f whatever the law",
          "[constitutive][registry][conformance]") {
  // The linear-softening bars carry ½·EA·ε_p·ε_r·L0 = G_f·A_f (bar_calibration.hpp); each law's
  // calibration of them, with the settings of each of its samples, must break after exactly that
  // work.  Round-off only (a logarithm, an exponential and ~10 operations): 1e-12 relative.
  for (const auto& info : ldem::law_registry()) {
    std::vector<ldem::BarLawSettings> settings{info.defaults};
    for (const auto& s : ldem::sample_laws(info.name)) settings.push_back(s.settings);
    for (const auto& setting : settings) {
      for (const auto& linear : ldem::linear_sample_bars()) {
        const double gf_af =
            0.5 * linear.stiffness * linear.peak_strain * linear.ultimate_strain * kRestLength;
        const auto p = ldem::calibrate_bar_law(setting, linear);
        INFO("law " << info.name << ", eps_r,linear = " << linear.ultimate_strain
                    << ", eps_u = " << p.ultimate_strain);
        CHECK(p.stiffness == linear.stiffness);
        CHECK(p.peak_strain == linear.peak_strain);
        CHECK(p.ultimate_strain > p.peak_strain);
        ldem::visit_bar_law(setting, [&](const auto& law) {
          const auto bar = law.at(p.stiffness, p.peak_strain, p.ultimate_strain);
          CHECK(bar.fracture_work(kRestLength) == Approx(gf_af).epsilon(1e-12));
          const BarHistory broken{p.ultimate_strain, 0.0};
          CHECK(bar.broken(broken));
          CHECK(bar.dissipated_energy(broken, kRestLength) == Approx(gf_af).epsilon(1e-12));
        });
      }
    }
  }
}

TEST_CASE("bar force is dE/dstrain / L0 on the elastic and secant branches",
          "[constitutive][conformance]") {
  // Stored energy is quadratic in ε on each branch (the secant of a fixed history), so the
  // central difference has no truncation error; what is left is rounding, ~ 1e-16·ε/h relative.
  // With h = 1e-4·|ε| that is ~ 1e-12; 1e-9 allows for it and still catches a wrong branch
  // stiffness (an O(1) error).  Every ε ± h stays on one branch: ε ≤ 0.7·ε_max on the secant, and
  // in compression |ε| ≤ ε_p/2, elastic for every sample (a crushing law's ε_pc is beyond −ε_p).
  for (const auto& s : every_sample()) {
    INFO(describe(s));
    const auto& p = s.sample.bar;
    with_bar(s, [&](const auto& bar) {
      for (const double max_strain :
           {0.0, softening_strain(p, 0.3), softening_strain(p, 0.9), 1.5 * p.ultimate_strain}) {
        const double reach = std::max(max_strain, p.peak_strain);
        for (const double strain :
             {-0.5 * p.peak_strain, -0.1 * p.peak_strain, 0.1 * reach, 0.4 * reach, 0.7 * reach}) {
          INFO("max strain " << max_strain << ", strain " << strain);
          const double h = 1e-4 * std::abs(strain);
          const BarHistory before{max_strain, 0.0};
          const double dE = bar.stored_energy(strain + h, before, kRestLength) -
                            bar.stored_energy(strain - h, before, kRestLength);
          BarHistory history = before;
          const double force = bar.force(strain, history);
          CHECK(history.max_strain == std::max(max_strain, strain));
          const double scale = p.stiffness * p.peak_strain;  // peak force
          CHECK(force == Approx(dE / (2.0 * h) / kRestLength).epsilon(1e-9).margin(1e-12 * scale));
          CHECK(force == Approx(p.stiffness * bar.secant_ratio(strain, before) * strain)
                             .epsilon(1e-14)
                             .margin(1e-300));
          if (strain > 0.0)
            CHECK(bar.secant_ratio(strain, before) == bar.tension_integrity(before));
        }
      }
    });
  }
}

TEST_CASE("energy dissipated by monotonic loading to failure is the fracture work",
          "[constitutive][conformance]") {
  // Drive ε from 0 to 1.2·ε_u in N equal steps through `force` (the hot-loop function, with its
  // history), integrate W = Σ ½(F_i + F_i+1)·Δε·L0, and compare W − stored energy with
  // `dissipated_energy` at every step and with `fracture_work` at the end.
  // Error bound without knowing the law's shape: on a step the exact integral and the trapezoid
  // both lie between h·min F and h·max F over the step, so they differ by at most
  // h·(max − min)·L0; on a step where the force is monotone that is h·|F_i+1 − F_i|·L0, and the
  // step holding the peak ε_p adds h·(F_p − min)·L0.  The sum over steps is ~ 2·h·F_p·L0, 2e-5 of
  // the fracture work with N = 100003 (and 1e-10 for summation rounding): tight enough to catch
  // any inconsistent formula, loose enough for any admissible law shape.
  const int steps = 100003;  // prime, so the kinks fall inside steps, not on step ends
  for (const auto& s : every_sample()) {
    INFO(describe(s));
    const auto& p = s.sample.bar;
    with_bar(s, [&](const auto& bar) {
      const double fracture_work = bar.fracture_work(kRestLength);
      const double peak_force = p.stiffness * p.peak_strain;
      const double h = 1.2 * p.ultimate_strain / steps;
      BarHistory history;
      double work = 0.0, previous_force = 0.0, previous_dissipation = 0.0, bound = 0.0;
      int mismatches = 0, dissipation_decreases = 0;
      double worst = 0.0;
      for (int i = 1; i <= steps; ++i) {
        const double strain = i * h;
        const double force = bar.force(strain, history);
        work += 0.5 * (previous_force + force) * h * kRestLength;
        double spread = std::abs(force - previous_force);
        if (strain - h < p.peak_strain && strain >= p.peak_strain) {
          spread = peak_force - std::min(force, previous_force);
        }
        bound += h * spread * kRestLength;
        previous_force = force;
        const double dissipated = work - bar.stored_energy(strain, history, kRestLength);
        const double ledger = bar.dissipated_energy(history, kRestLength);
        const double tolerance = bound + 1e-10 * fracture_work;
        worst = std::max(worst, std::abs(dissipated - ledger) / tolerance);
        if (std::abs(dissipated - ledger) > tolerance) ++mismatches;
        if (ledger < previous_dissipation) ++dissipation_decreases;
        previous_dissipation = ledger;
      }
      INFO("bound " << bound << " J of " << fracture_work << " J; worst error / bound " << worst);
      CHECK(mismatches == 0);
      CHECK(dissipation_decreases == 0);  // second law: damage never gives energy back
      REQUIRE(bar.broken(history));
      CHECK(bar.stored_energy(1.2 * p.ultimate_strain, history, kRestLength) == 0.0);
      CHECK(std::abs(work - fracture_work) <= bound + 1e-10 * fracture_work);
      CHECK(bar.dissipated_energy(history, kRestLength) == Approx(fracture_work).epsilon(1e-14));
    });
  }
}

TEST_CASE("damage is irreversible and unloading and reloading follow the secant",
          "[constitutive][conformance]") {
  // Relative 1e-12: the secant force ε·F_env(ε_max)/ε_max is a few roundings from the value
  // written here in another order.
  constexpr double tight = 1e-12;
  for (const auto& s : every_sample()) {
    INFO(describe(s));
    const auto& p = s.sample.bar;
    with_bar(s, [&](const auto& bar) {
      const double ea = p.stiffness, ep = p.peak_strain;
      const double first = softening_strain(p, 0.4), second = softening_strain(p, 0.8);
      // Load to `first`: elastic to ε_p, then a softening envelope (force falls as ε grows).
      BarHistory history;
      double previous = 0.0;
      for (int i = 1; i <= 100; ++i) {
        const double strain = first * (i / 100.0);
        const double before = history.max_strain;
        const double force = bar.force(strain, history);
        if (strain <= ep) CHECK(force == Approx(ea * strain).epsilon(tight));
        if (strain > ep && i > 1 && strain - first / 100.0 > ep) CHECK(force <= previous);
        CHECK(history.max_strain >= before);
        previous = force;
      }
      REQUIRE(history.max_strain == first);
      BarHistory probe_history;
      const double envelope_first = bar.force(first, probe_history);  // fresh bar: the envelope
      CHECK(envelope_first > 0.0);
      CHECK(envelope_first < ea * first);
      const double secant = envelope_first / first;
      const double dissipated = bar.dissipated_energy(history, kRestLength);
      CHECK(dissipated > 0.0);
      CHECK(bar.damage(history) == Approx(1.0 - secant / ea).epsilon(tight));

      // Unload to −ε_p/2 and reload to `first`: the secant both ways, compression elastic; the
      // history and the dissipated energy stay put.
      std::vector<double> cycle;
      for (int i = 100; i >= -50; --i) cycle.push_back(first * (i / 100.0));
      for (int i = -50; i <= 100; ++i) cycle.push_back(first * (i / 100.0));
      for (double& strain : cycle) strain = std::max(strain, -0.5 * ep);
      for (const double strain : cycle) {
        INFO("strain " << strain);
        const double expected = strain < 0.0 ? ea * strain : secant * strain;
        CHECK(bar.force(strain, history) == Approx(expected).epsilon(tight).margin(1e-300));
        CHECK(history.max_strain == first);
        CHECK(bar.dissipated_energy(history, kRestLength) == dissipated);
      }
      // Past `first` the envelope again, up to `second`.
      for (int i = 1; i <= 100; ++i) {
        const double strain = first + (second - first) * (i / 100.0);
        BarHistory fresh;
        const double envelope = bar.force(strain, fresh);
        CHECK(bar.force(strain, history) == Approx(envelope).epsilon(tight));
        CHECK(history.max_strain == strain);
      }
      CHECK(bar.dissipated_energy(history, kRestLength) > dissipated);
      // Unloading from `second` uses the new, softer secant.
      const double probe = 0.5 * first;
      BarHistory fresh;
      const double envelope_second = bar.force(second, fresh);
      const double softer = bar.force(probe, history);
      CHECK(softer == Approx(probe * envelope_second / second).epsilon(tight));
      CHECK(softer < secant * probe);
      CHECK(ep < first);  // the branch under test really is the softening one
    });
  }
}

TEST_CASE("a broken bar carries no tension whatever the strain", "[constitutive][conformance]") {
  for (const auto& s : every_sample()) {
    INFO(describe(s));
    const double eu = s.sample.bar.ultimate_strain;
    with_bar(s, [&](const auto& bar) {
      BarHistory history;
      CHECK_FALSE(bar.broken(history));
      (void)bar.force(0.999 * eu, history);
      CHECK_FALSE(bar.broken(history));
      (void)bar.force(1.05 * eu, history);
      REQUIRE(bar.broken(history));
      CHECK(bar.damage(history) == 1.0);
      for (const double strain : {1e-9 * eu, 0.1 * eu, 0.99 * eu, eu, 1.05 * eu, 2.0 * eu}) {
        INFO("strain " << strain);
        // Exactly zero, not small: a broken bar must not pull its nodes at all.
        CHECK(bar.force(strain, history) == 0.0);
        CHECK(bar.stored_energy(strain, history, kRestLength) == 0.0);
      }
      CHECK(history.max_strain == 2.0 * eu);  // the history still records the largest strain
    });
  }
}

TEST_CASE("compression is elastic whatever the tensile history even once broken",
          "[constitutive][conformance]") {
  // Down to −ε_p/2, where no sample crushes (see above).
  for (const auto& s : every_sample()) {
    INFO(describe(s));
    const auto& p = s.sample.bar;
    with_bar(s, [&](const auto& bar) {
      for (const double max_strain :
           {0.0, 0.5 * p.peak_strain, softening_strain(p, 0.5), 1.5 * p.ultimate_strain}) {
        for (const double strain : {-1e-3 * p.peak_strain, -0.5 * p.peak_strain}) {
          INFO("max strain " << max_strain << ", strain " << strain);
          BarHistory history{max_strain, 0.0};
          // One multiplication each side: bit-identical.
          CHECK(bar.force(strain, history) == p.stiffness * strain);
          CHECK(history.max_strain == max_strain);
          CHECK_FALSE(bar.crushed(history));
          CHECK(bar.stored_energy(strain, history, kRestLength) ==
                Approx(0.5 * p.stiffness * strain * strain * kRestLength).epsilon(1e-15));
        }
      }
    });
  }
}
