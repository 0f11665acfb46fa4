// The one list of bar laws is RegisteredLaws (law_registry.hpp); everything here is generated
// from it.
#include "law_registry.hpp"

#include <stdexcept>
#include <utility>

namespace ldem {
namespace {

template <class L>
LawInfo info_of() {
  return {std::string(L::name),
          std::string(L::summary),
          std::string(L::reference),
          std::string(L::documentation),
          L::keys(),
          typename L::Settings{}};
}

template <class... L>
std::vector<LawInfo> infos(std::tuple<L...>*) {
  return {info_of<L>()...};
}

// f(std::type_identity<L>{}) for the registered law called `name`; false if there is none.
template <class F, class... L>
bool with_named_law(std::string_view name, F&& f, std::tuple<L...>*) {
  return ((L::name == name ? (f(std::type_identity<L>{}), true) : false) || ...);
}

[[noreturn]] void unknown(std::string_view what, std::string_view name) {
  throw std::invalid_argument(std::string(what) + ": law = \"" + std::string(name) +
                              "\" is not registered");
}

}  // namespace

const std::vector<LawInfo>& law_registry() {
  static const std::vector<LawInfo> list = infos(static_cast<RegisteredLaws::Laws*>(nullptr));
  return list;
}

const LawInfo* find_law(std::string_view name) {
  for (const auto& info : law_registry()) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

std::string_view bar_law_name(const BarLawSettings& settings) {
  return visit_law_type(settings, [](auto law, const auto&) { return decltype(law)::type::name; });
}

BarLawSettings parse_law_settings(std::string_view name, const MaterialKeys& keys) {
  BarLawSettings out;
  const bool found = with_named_law(
      name, [&](auto law) { out = decltype(law)::type::parse(keys); },
      static_cast<RegisteredLaws::Laws*>(nullptr));
  if (!found) unknown("parse_law_settings", name);
  return out;
}

BarParams calibrate_bar_law(const BarLawSettings& settings, const BarParams& linear) {
  return visit_law_type(
      settings, [&](auto law, const auto& s) { return decltype(law)::type::calibrate(s, linear); });
}

void check_bar_law_calibration(const BarLawSettings& settings,
                               const std::vector<double>& peak_strain,
                               const std::vector<double>& ultimate_strain) {
  visit_law_type(settings, [&](auto law, const auto& s) {
    decltype(law)::type::check_calibration(s, peak_strain, ultimate_strain);
  });
}

bool law_keeps_min_strain(const BarLawSettings& settings) {
  return visit_bar_law(
      settings, [](const auto& kernel) { return std::decay_t<decltype(kernel)>::kMinStrain; });
}

std::vector<BarLawSample> sample_laws(std::string_view name) {
  std::vector<BarLawSample> out;
  const bool found = with_named_law(
      name,
      [&](auto law) {
        for (const auto& s : decltype(law)::type::samples()) out.push_back({s.settings, s.bar});
      },
      static_cast<RegisteredLaws::Laws*>(nullptr));
  if (!found) unknown("sample_laws", name);
  return out;
}

}  // namespace ldem
