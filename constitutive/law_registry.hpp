#pragma once
// The bar laws ldem knows, in one explicit list (no static initialisers, no registration
// macros): `RegisteredLaws` below.  A law is a header of its own that meets the contract of
// bar_law.hpp; adding it here is the one line that makes it selectable by
// `material.law = "<name>"`, read by the case file, calibrated by the lattice, run by the bar
// loops (explicit and quasi-static) and the stiffness assembly, and checked by
// tests/constitutive/law_conformance_test.cpp, which runs over every registered law.
//
// A network has one law (Bars::law_settings holds its law-wide settings; the variant's
// alternative says which law it is).  The bar loops call `visit_bar_law` once per loop: the
// loop body is a template on the law's kernel, so no bar pays for a virtual call, a branch on the
// law or a string.
#include <cstddef>
#include <string>
#include <string_view>
#include <tuple>
#include <variant>
#include <vector>

#include "bar_law.hpp"
#include "exponential_softening.hpp"
#include "rocha_bilinear_law.hpp"

namespace ldem {

template <class... L>
struct LawList {
  using Settings = std::variant<typename L::Settings...>;
  using Laws = std::tuple<L...>;
};

// The registry: every bar law, in a fixed order (the first is the default).
using RegisteredLaws = LawList<RochaBilinearLaw, ExponentialSoftening>;

// Law-wide settings of a network's law; the alternative says which law.
using BarLawSettings = RegisteredLaws::Settings;

// f(kernel) for the law of `settings` (bar_law.hpp: the kernel fixes the bar loop's law at
// compile time).  Call it once per loop, around the loop.
template <class F>
decltype(auto) visit_bar_law(const BarLawSettings& settings, F&& f) {
  return std::visit(
      [&](const auto& s) -> decltype(auto) {
        using Law = typename std::decay_t<decltype(s)>::Law;
        return Law::with_kernel(s, f);
      },
      settings);
}

// g(law_tag, settings) with the law type: g(std::type_identity<L>{}, settings).
template <class G>
decltype(auto) visit_law_type(const BarLawSettings& settings, G&& g) {
  return std::visit(
      [&](const auto& s) -> decltype(auto) {
        using Law = typename std::decay_t<decltype(s)>::Law;
        return g(std::type_identity<Law>{}, s);
      },
      settings);
}

struct LawInfo {
  std::string name;                    // input keyword, e.g. law = "rocha_bilinear"
  std::string summary;                 // one line: what the law does
  std::string reference;               // paper / equation / code it implements
  std::string documentation;           // its [material] keys and how it is calibrated
  std::vector<std::string_view> keys;  // its own [material] keys
  BarLawSettings defaults;             // its settings with every key left out
};

// Every registered law, in the order of RegisteredLaws.
const std::vector<LawInfo>& law_registry();

// The law called `name`, or nullptr if there is none.
const LawInfo* find_law(std::string_view name);

// The name of the law of `settings`.
std::string_view bar_law_name(const BarLawSettings& settings);

// The law `name`'s settings from its own [material] keys.  Throws std::invalid_argument for a
// name that is not registered.
BarLawSettings parse_law_settings(std::string_view name, const MaterialKeys& keys);

// From the linear-softening bar with a bar's G_f·A_f to the bar of the law of `settings`.
BarParams calibrate_bar_law(const BarLawSettings& settings, const BarParams& linear);

// The law's checks on a calibrated network's columns (throws std::invalid_argument).
void check_bar_law_calibration(const BarLawSettings& settings,
                               const std::vector<double>& peak_strain,
                               const std::vector<double>& ultimate_strain);

// Whether the law of `settings` keeps the compressive history ε_min (State::min_strain).
bool law_keeps_min_strain(const BarLawSettings& settings);

// Conformance parameter sets of the law `name` (a few, each physically meaningful).
struct BarLawSample {
  BarLawSettings settings;
  BarParams bar;
};
// Throws std::invalid_argument for a name that is not registered.
std::vector<BarLawSample> sample_laws(std::string_view name);

}  // namespace ldem
