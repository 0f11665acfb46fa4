#pragma once
// Exponential tension softening of a bar, the Hillerborg fictitious crack with the exponential
// σ(w) of Petersson (1981, Report TVBM-1006, Lund) and Cornelissen, Hordijk & Reinhardt (1986,
// Heron 31(2)) in its pure exponential form [docs/theory.md §2, "Exponential softening"].
//
//   strain     ε = (l − L0) / L0 of the current bar length.
//   compression (ε ≤ 0):  F = EA·ε, always (no compressive failure).
//   tension envelope:     F = EA·ε                                    for 0 ≤ ε ≤ ε_p
//                         F = EA·ε_p·exp(−(ε − ε_p)/ε_s)               for ε_p < ε < ε_u
//                         F = 0                                        for ε ≥ ε_u (broken for
//                         good)
//   unloading/reloading:  on the secant to the origin from the largest strain reached ε_max.
//
// The infinite tail.  The exponential never reaches zero, so a bar would never break and its
// fracture work ½·EA·ε_p²·L0 + EA·ε_p·ε_s·L0 would only be reached at infinite strain.  The law
// cuts the tail where the force has fallen to the residual ratio ρ of the peak force
// (material.residual_force_ratio, default 0.01):
//   ε_u = ε_p + ε_s·ln(1/ρ),   F(ε_u⁻) = ρ·EA·ε_p,
// and the bar breaks there: the force drops to zero and the energy the secant branch stored at
// ε_u⁻ is dissipated with it.  The work to failure is the envelope's area up to ε_u,
//   W_t = ½·EA·ε_p²·L0 + (1 − ρ)·EA·ε_p·ε_s·L0,
// and the calibration corrects ε_s for the cut so that W_t equals the bar's G_f·A_f exactly:
// with k_r = 2·G_f·A_f/(EA·ε_p²·L0) (the ratio ε_r/ε_p of the linear law with that energy,
// bar_calibration.hpp),  ε_s = ε_p·(k_r − 1) / (2·(1 − ρ)).  k_r > 1 (no snap-back) is the same
// condition as for the linear law.
//
// Per bar the law needs EA, ε_p and ε_u (the common columns, bar_law.hpp); ε_s follows from them
// and ρ: ε_s = (ε_u − ε_p)/ln(1/ρ).  State: ε_max.  Dissipated energy as a function of ε_max:
// the envelope work to ε_max minus what the secant stores there, W_t once broken.
#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

#include "bar_calibration.hpp"
#include "bar_law.hpp"

namespace ldem {

struct ExponentialSofteningBar {
  double stiffness = 0.0;         // EA [N]
  double peak_strain = 0.0;       // ε_p
  double ultimate_strain = 0.0;   // ε_u: the cut
  double softening_strain = 0.0;  // ε_s
  double residual_ratio = 0.01;   // ρ = F(ε_u⁻)/F_p

  [[nodiscard]] double envelope_force(double strain) const {
    if (strain <= peak_strain) return stiffness * strain;
    if (strain >= ultimate_strain) return 0.0;
    return stiffness * peak_strain * std::exp(-(strain - peak_strain) / softening_strain);
  }
  // Area under the envelope from 0 to ε ≤ ε_u, per unit rest length [N].
  [[nodiscard]] double envelope_work(double strain) const {
    const double elastic = 0.5 * stiffness * peak_strain * peak_strain;
    if (strain <= peak_strain) return 0.5 * stiffness * strain * strain;
    if (strain >= ultimate_strain) {
      return elastic + (1.0 - residual_ratio) * stiffness * peak_strain * softening_strain;
    }
    return elastic + stiffness * peak_strain * softening_strain *
                         (1.0 - std::exp(-(strain - peak_strain) / softening_strain));
  }
  [[nodiscard]] double integrity(double max_strain) const {
    if (max_strain <= peak_strain) return 1.0;
    return envelope_force(max_strain) / (stiffness * max_strain);
  }

  [[nodiscard]] double force(double strain, BarHistory& h) const {
    h.max_strain = std::max(h.max_strain, strain);
    if (h.max_strain <= peak_strain || strain <= 0.0) return stiffness * strain;
    return strain * envelope_force(h.max_strain) / h.max_strain;
  }
  [[nodiscard]] double stored_energy(double strain, const BarHistory& h, double l0) const {
    const double k = strain <= 0.0 ? stiffness : stiffness * integrity(h.max_strain);
    return 0.5 * k * strain * strain * l0;
  }
  [[nodiscard]] double dissipated_energy(const BarHistory& h, double l0) const {
    if (h.max_strain <= peak_strain) return 0.0;
    if (h.max_strain >= ultimate_strain) return fracture_work(l0);
    const double f = envelope_force(h.max_strain);
    return (envelope_work(h.max_strain) - 0.5 * f * h.max_strain) * l0;
  }
  [[nodiscard]] double secant_ratio(double strain, const BarHistory& h) const {
    return strain > 0.0 ? integrity(h.max_strain) : 1.0;
  }
  [[nodiscard]] double tension_integrity(const BarHistory& h) const {
    return integrity(h.max_strain);
  }
  [[nodiscard]] double damage(const BarHistory& h) const { return 1.0 - integrity(h.max_strain); }
  [[nodiscard]] bool broken(const BarHistory& h) const { return h.max_strain >= ultimate_strain; }
  [[nodiscard]] bool crushed(const BarHistory&) const { return false; }
  [[nodiscard]] double fracture_work(double l0) const {
    return envelope_work(ultimate_strain) * l0;
  }
};

struct ExponentialSofteningKernel {
  static constexpr bool kMinStrain = false;
  double residual_ratio;
  double inverse_log;  // 1/ln(1/ρ)
  [[nodiscard]] ExponentialSofteningBar at(double stiffness, double peak, double ultimate) const {
    return {stiffness, peak, ultimate, (ultimate - peak) * inverse_log, residual_ratio};
  }
};

struct ExponentialSoftening {
  static constexpr std::string_view name = "exponential_softening";
  static constexpr std::string_view summary =
      "Exponential tension softening F = EA·ε_p·exp(−(ε − ε_p)/ε_s), cut at the residual force "
      "ρ·F_p with ε_s corrected so that the work to failure is G_f·A_f; unloading on the "
      "secant, compression elastic";
  static constexpr std::string_view reference =
      "Petersson 1981 (TVBM-1006); Cornelissen, Hordijk & Reinhardt 1986 (Heron 31(2)); "
      "Hillerborg, Modéer & Petersson 1976";
  static constexpr std::string_view documentation =
      "material.residual_force_ratio ρ in (0, 0.5] (default 0.01): the tail is cut where the "
      "force has fallen to ρ·F_p (ε_u = ε_p + ε_s·ln(1/ρ)). The softening length follows from "
      "fracture_energy: ε_s = ε_p·(k_r − 1)/(2(1 − ρ)), k_r = 2·G_f·A_f/(EA·ε_p²·L0); "
      "ultimate_strain and ultimate_ratio belong to rocha_bilinear.";

  struct Settings {
    using Law = ExponentialSoftening;
    double residual_force_ratio = 0.01;  // ρ
  };

  static std::vector<std::string_view> keys() { return {"residual_force_ratio"}; }

  static Settings parse(const MaterialKeys& t) {
    for (const char* key : {"ultimate_strain", "ultimate_ratio"}) {
      t.check(!t.has(key), key,
              "belongs to law = \"rocha_bilinear\": the exponential softening follows from "
              "fracture_energy (its tail from residual_force_ratio)");
    }
    Settings s;
    s.residual_force_ratio = t.number_or("residual_force_ratio", s.residual_force_ratio,
                                         "the force at the cut over the peak force ρ");
    t.check(s.residual_force_ratio > 0.0 && s.residual_force_ratio <= 0.5, "residual_force_ratio",
            "is out of range: the force at the cut over the peak force must lie in (0, 0.5]");
    return s;
  }

  static BarParams calibrate(const Settings& s, const BarParams& linear) {
    const double rho = s.residual_force_ratio;
    const double kr = linear.ultimate_strain / linear.peak_strain;
    const double softening = linear.peak_strain * (kr - 1.0) / (2.0 * (1.0 - rho));
    return {linear.stiffness, linear.peak_strain,
            linear.peak_strain + softening * std::log(1.0 / rho)};
  }

  static void check_calibration(const Settings&, const std::vector<double>&,
                                const std::vector<double>&) {}

  static std::vector<LawSample<ExponentialSoftening>> samples() {
    std::vector<LawSample<ExponentialSoftening>> out;
    for (const double rho : {0.01, 0.2}) {
      const Settings s{rho};
      for (const BarParams& bar : linear_sample_bars()) out.push_back({s, calibrate(s, bar)});
    }
    return out;
  }

  template <class F>
  static decltype(auto) with_kernel(const Settings& s, F&& f) {
    return f(ExponentialSofteningKernel{s.residual_force_ratio,
                                        1.0 / std::log(1.0 / s.residual_force_ratio)});
  }
};

}  // namespace ldem
