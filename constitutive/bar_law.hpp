#pragma once
// What a bar law is, for the bar loops, the network and the registry [docs/architecture.md,
// "Add a bar law"].
//
// A law is a value type with pure functions.  Three parts:
//   Params   one bar's parameters.  Every law of a lattice has the three per-bar columns of
//            `BarParams` (network/network.hpp stores them): the elastic stiffness EA (the critical
//            time step and the elastic stiffness matrix use it whatever the law), the peak strain
//            ε_p (where damage starts) and the strain ε_u at and beyond which the bar carries no
//            tension, broken for good (crack post-processing counts ε_max ≥ ε_u).  What is the
//            same for every bar of a network (a softening shape, a residual force ratio) is the
//            law's `Settings`, held once per network (Bars::law_settings).
//   State    one bar's history, `BarHistory`: the largest tensile strain reached and, for a law
//            that fails in compression, the most compressive one (State::max_strain, min_strain).
//   evaluate the functions of `Bar` below, from the parameters and the history alone, so that
//            force, energy and state always move together and the ledger never depends on the
//            order of calls.
//
// A registered law L (constitutive/law_registry.hpp lists them) provides
//   static constexpr std::string_view name, summary, reference, documentation;
//   struct Settings { using Law = L; ... };          law-wide parameters, default = the law's own
//   static std::vector<std::string_view> keys();     its own [material] keys
//   static Settings parse(const MaterialKeys&);      reads them (errors name file, key, value)
//   static BarParams calibrate(const Settings&, const BarParams& linear);
//       from the bar of Rocha's linear softening with the bar's G_f·A_f (bar_calibration.hpp:
//       ½·EA·ε_p·ε_r·L0 = G_f·A_f) to this law's bar with the same fracture work
//   static void check_calibration(const Settings&, const std::vector<double>& peak_strain,
//                                 const std::vector<double>& ultimate_strain);
//       throws std::invalid_argument naming what a calibrated network cannot be (or does nothing)
//   static std::vector<LawSample<L>> samples();      conformance parameter sets
//   template <class F> static decltype(auto) with_kernel(const Settings&, F&& f);
//       calls f(kernel) once, with a kernel whose type fixes everything the bar loop needs at
//       compile time (the bar loops are templates on it: no virtual call, no branch on the law)
//
// A kernel K has `static constexpr bool kMinStrain` (whether the history has ε_min, so whether
// State::min_strain is kept) and `Bar at(double stiffness, double peak, double ultimate) const`;
// a `Bar` has the functions checked by `BarLawBar` below.
#include <concepts>
#include <string>
#include <string_view>
#include <vector>

namespace ldem {

// The per-bar parameter columns every law shares (see above).
struct BarParams {
  double stiffness = 0.0;        // EA [N]
  double peak_strain = 0.0;      // ε_p
  double ultimate_strain = 0.0;  // ε_u: no tension for ε_max ≥ ε_u (broken for good)
};

// One bar's history.  max_strain ≥ 0 always; min_strain ≤ 0 is used by laws with kMinStrain.
struct BarHistory {
  double max_strain = 0.0;
  double min_strain = 0.0;
};

template <class B>
concept BarLawBar = requires(const B bar, double strain, double length, BarHistory& h,
                             const BarHistory& ch) {
  // Axial force [N] at engineering strain ε; advances the history in place.
  { bar.force(strain, h) } -> std::same_as<double>;
  // Energy stored at ε on the current branch [J] (rest length L0 [m]).
  { bar.stored_energy(strain, ch, length) } -> std::same_as<double>;
  // Energy dissipated so far, a function of the history alone [J]; fracture_work(L0) once broken.
  { bar.dissipated_energy(ch, length) } -> std::same_as<double>;
  // Secant stiffness / EA on the branch of strain ε (tension: ε_max; compression: ε_min or 1).
  { bar.secant_ratio(strain, ch) } -> std::same_as<double>;
  // Secant stiffness / EA in tension, from ε_max (the elastic stiffness matrix of a damaged state).
  { bar.tension_integrity(ch) } -> std::same_as<double>;
  // 1 − the smaller of the tension and compression secant ratios (output).
  { bar.damage(ch) } -> std::same_as<double>;
  { bar.broken(ch) } -> std::same_as<bool>;   // ε_max ≥ ε_u
  { bar.crushed(ch) } -> std::same_as<bool>;  // crushed for good in compression
  // Energy to break the bar in tension [J]: G_f·A_f of its calibration.
  { bar.fracture_work(length) } -> std::same_as<double>;
};

// The [material] keys of one law, as the case reader offers them (io/case_file.cpp implements
// it over its TOML table, so a law's parser needs no TOML and every error names the file, the
// key and the value exactly as the reader's own errors do).
class MaterialKeys {
 public:
  virtual ~MaterialKeys() = default;
  [[nodiscard]] virtual bool has(std::string_view key) const = 0;
  [[nodiscard]] virtual double number(std::string_view key, std::string_view meaning) const = 0;
  // Index of the key's string value in `names`; an error listing them otherwise.
  [[nodiscard]] virtual std::size_t choice(std::string_view key,
                                           const std::vector<std::string_view>& names,
                                           std::string_view meaning) const = 0;
  // Throws the reader's error for `key` (its value quoted when present).
  [[noreturn]] virtual void fail(std::string_view key, std::string_view message) const = 0;
  void check(bool ok, std::string_view key, std::string_view message) const {
    if (!ok) fail(key, message);
  }
  [[nodiscard]] double number_or(std::string_view key, double fallback,
                                 std::string_view meaning) const {
    return has(key) ? number(key, meaning) : fallback;
  }
};

// One conformance parameter set: the law's settings and one bar.
template <class L>
struct LawSample {
  typename L::Settings settings;
  BarParams bar;
};

}  // namespace ldem
