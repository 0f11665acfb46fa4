#pragma once
// Per-bar outputs of the bar law's history that both solvers report (damage, crushed bars),
// through the registry's kernel of the network's law (constitutive/law_registry.hpp).
#include <cstddef>
#include <vector>

#include "../network/network.hpp"
#include "state.hpp"

namespace ldem {

// The history of bar b in `s` (ε_min only where the law keeps it).
template <class Law>
[[nodiscard]] inline BarHistory bar_history(const State& s, std::size_t b) {
  BarHistory h{s.max_strain[b], 0.0};
  if constexpr (Law::kMinStrain) h.min_strain = s.min_strain[b];
  return h;
}

// Per-bar damage 1 − secant stiffness/EA (the larger of tension and compression; 1 if broken).
[[nodiscard]] inline std::vector<double> bar_law_damage(const Bars& bars, const State& s) {
  std::vector<double> d(bars.size());
  visit_bar_law(bars.law_settings, [&](const auto& law) {
    using Law = std::decay_t<decltype(law)>;
    for (std::size_t b = 0; b < d.size(); ++b) {
      const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
      d[b] = bar.damage(bar_history<Law>(s, b));
    }
  });
  return d;
}

// Bars crushed for good in compression (0 for a law without compressive failure).
[[nodiscard]] inline std::size_t count_crushed_bars(const Bars& bars, const State& s) {
  std::size_t count = 0;
  visit_bar_law(bars.law_settings, [&](const auto& law) {
    using Law = std::decay_t<decltype(law)>;
    if constexpr (Law::kMinStrain) {
      for (std::size_t b = 0; b < s.min_strain.size(); ++b) {
        const auto bar = law.at(bars.stiffness[b], bars.peak_strain[b], bars.ultimate_strain[b]);
        count += bar.crushed(bar_history<Law>(s, b));
      }
    }
  });
  return count;
}

}  // namespace ldem
