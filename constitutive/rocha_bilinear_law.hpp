#pragma once
// Rocha's bilinear law (rocha_bilinear.hpp) as a registered bar law (bar_law.hpp): its
// [material] keys, its calibration, its conformance samples and the kernels the bar loops are
// instantiated with.  The physics is in rocha_bilinear.hpp; this file only maps it onto the
// contract, calling the same functions the bar loops have always called (same bits).
#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "bar_calibration.hpp"
#include "bar_law.hpp"
#include "rocha_bilinear.hpp"

namespace ldem {

// One bar of Rocha's law; kCrush: with compressive failure (the history keeps ε_min).
template <bool kCrush>
struct RochaBilinearBar {
  RochaBilinear law;

  [[nodiscard]] double force(double strain, BarHistory& h) const {
    if constexpr (kCrush) {
      return law.force(strain, h.max_strain, h.min_strain);
    } else {
      return law.force(strain, h.max_strain);
    }
  }
  [[nodiscard]] double stored_energy(double strain, const BarHistory& h, double l0) const {
    if constexpr (kCrush) {
      return law.stored_energy(strain, h.max_strain, h.min_strain, l0);
    } else {
      return law.stored_energy(strain, h.max_strain, l0);
    }
  }
  [[nodiscard]] double dissipated_energy(const BarHistory& h, double l0) const {
    if constexpr (kCrush) {
      return law.dissipated_energy(h.max_strain, h.min_strain, l0);
    } else {
      return law.dissipated_energy(h.max_strain, l0);
    }
  }
  [[nodiscard]] double secant_ratio(double strain, const BarHistory& h) const {
    if (strain > 0.0) return law.integrity(h.max_strain);
    if constexpr (kCrush) return law.compressive_integrity(h.min_strain);
    return 1.0;
  }
  [[nodiscard]] double tension_integrity(const BarHistory& h) const {
    return law.integrity(h.max_strain);
  }
  [[nodiscard]] double damage(const BarHistory& h) const {
    const double d = law.damage(h.max_strain);
    if constexpr (kCrush) return std::max(d, 1.0 - law.compressive_integrity(h.min_strain));
    return d;
  }
  [[nodiscard]] bool broken(const BarHistory& h) const { return law.broken(h.max_strain); }
  [[nodiscard]] bool crushed(const BarHistory& h) const {
    if constexpr (kCrush) return law.crushed(h.min_strain);
    return false;
  }
  [[nodiscard]] double fracture_work(double l0) const { return law.fracture_work(l0); }
};

template <bool kCrush>
struct RochaBilinearKernel {
  static constexpr bool kMinStrain = kCrush;
  double kink_position, kink_force_ratio, compressive_strength_ratio, compressive_energy_ratio;
  [[nodiscard]] RochaBilinearBar<kCrush> at(double stiffness, double peak, double ultimate) const {
    RochaBilinear law{stiffness, peak, ultimate, kink_position, kink_force_ratio};
    if constexpr (kCrush) {
      set_compressive_failure(law, compressive_strength_ratio, compressive_energy_ratio);
    }
    return {law};
  }
};

struct RochaBilinearLaw {
  static constexpr std::string_view name = "rocha_bilinear";
  static constexpr std::string_view summary =
      "Bilinear tension softening (linear to the peak, linear to zero at k_r·ε_p; optionally "
      "Petersson's bilinear softening with a kink), unloading on the secant, compression elastic "
      "unless compressive failure is asked for";
  static constexpr std::string_view reference =
      "Rocha 1989 after Hillerborg 1976; Kosteski, Iturrioz et al. (LDEM FGM paper) §2.1 Fig. 2; "
      "Petersson 1981 for the kink; BNRT CONSTIT_BI.f90";
  static constexpr std::string_view documentation =
      "material.softening = \"linear\" (default) | \"bilinear\"; with bilinear, "
      "kink_stress_ratio ψ in (0, 1) (default 1/3) and kink_strain_fraction r in (0, 1) "
      "(default 2/9), the fracture energy of the linear law kept. "
      "compressive_strength_ratio c in (0, 1000] and compressive_fracture_energy_ratio g > 0 "
      "(both or neither): bars crush at ε_pc = −c·ε_p and dissipate g times their tensile "
      "fracture work. The bar's force reaches zero at ε_r: ultimate_strain or ultimate_ratio, or "
      "the energy equality ½·EA·ε_p·ε_r·L0 = G_f·A_f.";

  struct Settings {
    using Law = RochaBilinearLaw;
    double kink_position = 1.0;               // r; 1 with ψ = 0: the linear softening
    double kink_force_ratio = 0.0;            // ψ
    double compressive_strength_ratio = 0.0;  // c; 0 = no compressive failure
    double compressive_energy_ratio = 0.0;    // g
  };

  static std::vector<std::string_view> keys() {
    return {"softening", "kink_stress_ratio", "kink_strain_fraction", "compressive_strength_ratio",
            "compressive_fracture_energy_ratio"};
  }

  static Settings parse(const MaterialKeys& t) {
    Settings s;
    // Softening shape: linear (Rocha's law) or bilinear (a kink, same fracture energy); the kink
    // defaults are Petersson's (1981): ψ = 1/3 at r = 2/9 of the range, w_k = 0.8·G_f/f_t of
    // w_c = 3.6·G_f/f_t.
    bool bilinear = false;
    if (t.has("softening")) {
      bilinear = t.choice("softening", {"linear", "bilinear"}, "softening shape") == 1;
    }
    for (const char* key : {"kink_stress_ratio", "kink_strain_fraction"}) {
      t.check(bilinear || !t.has(key), key,
              "needs softening = \"bilinear\" (the linear softening has no kink)");
    }
    const double psi =
        t.number_or("kink_stress_ratio", 1.0 / 3.0, "the force at the kink over the peak force ψ");
    t.check(psi > 0.0 && psi < 1.0, "kink_stress_ratio",
            "is out of range: the force at the kink over the peak force must lie in (0, 1)");
    const double r = t.number_or("kink_strain_fraction", 2.0 / 9.0,
                                 "the kink's position r in the softening range");
    t.check(r > 0.0 && r < 1.0, "kink_strain_fraction",
            "is out of range: the kink's position in the softening range must lie in (0, 1)");
    if (bilinear) {
      s.kink_position = r;
      s.kink_force_ratio = psi;
    }
    // Compressive failure of the bars: both keys or neither.
    if (t.has("compressive_strength_ratio") || t.has("compressive_fracture_energy_ratio")) {
      s.compressive_strength_ratio = t.number(
          "compressive_strength_ratio", "c = f_c/f_t of a bar: the compressive peak strain −c·ε_p");
      t.check(
          s.compressive_strength_ratio > 0.0 && s.compressive_strength_ratio <= 1000.0,
          "compressive_strength_ratio",
          "is out of range: the bar's compressive/tensile peak-strain ratio must lie in (0, 1000]");
      s.compressive_energy_ratio =
          t.number("compressive_fracture_energy_ratio",
                   "g = G_c/G_f: the energy to crush a bar over its tensile fracture work");
      t.check(s.compressive_energy_ratio > 0.0, "compressive_fracture_energy_ratio",
              "is out of range: the crushing energy over the tensile fracture energy must be > 0");
    }
    return s;
  }

  [[nodiscard]] static bool bilinear(const Settings& s) {
    return s.kink_position < 1.0 || s.kink_force_ratio > 0.0;
  }

  // The linear law is the calibration itself; the bilinear one keeps its fracture energy by
  // moving ε_r (bilinear_ultimate_strain).
  static BarParams calibrate(const Settings& s, const BarParams& linear) {
    BarParams p = linear;
    if (bilinear(s)) {
      p.ultimate_strain = bilinear_ultimate_strain(p.peak_strain, p.ultimate_strain,
                                                   s.kink_position, s.kink_force_ratio);
    }
    return p;
  }

  // Compressive failure: bars whose crushing branch would snap back (ε_rc > ε_pc), and the
  // smallest crushing-energy ratio g that would admit them all (g ≥ c²·ε_p/span).
  static void check_calibration(const Settings& s, const std::vector<double>& peak,
                                const std::vector<double>& ultimate) {
    if (!(s.compressive_strength_ratio > 0.0)) return;
    const double c = s.compressive_strength_ratio;
    std::size_t crush_snapback = 0;
    double needed_energy_ratio = 0.0;
    for (std::size_t b = 0; b < peak.size(); ++b) {
      const RochaBilinear law{1.0, peak[b], ultimate[b], s.kink_position, s.kink_force_ratio};
      const double need = c * c * law.peak_strain / law.tensile_span();
      if (s.compressive_energy_ratio < need) {
        ++crush_snapback;
        needed_energy_ratio = std::max(needed_energy_ratio, need);
      }
    }
    if (crush_snapback > 0) {
      std::ostringstream msg;
      msg << "material: " << crush_snapback
          << " bar(s) would snap back in compression (|eps_rc| < |eps_pc|): "
             "compressive_fracture_energy_ratio = "
          << s.compressive_energy_ratio
          << " is below the c^2*eps_p/eps_r these bars need; give at least " << needed_energy_ratio;
      throw std::invalid_argument(msg.str());
    }
  }

  // The linear law on every sample bar; the bilinear softening (Petersson's kink); and
  // compressive failure with g = c² (ε_rc/ε_pc = k_r, the tension's shape mirrored).
  static std::vector<LawSample<RochaBilinearLaw>> samples() {
    std::vector<LawSample<RochaBilinearLaw>> out;
    const Settings petersson{2.0 / 9.0, 1.0 / 3.0, 0.0, 0.0};
    const Settings crushing{1.0, 0.0, 8.0, 64.0};
    for (const Settings& s : {Settings{}, petersson, crushing}) {
      for (const BarParams& bar : linear_sample_bars()) out.push_back({s, calibrate(s, bar)});
    }
    return out;
  }

  template <class F>
  static decltype(auto) with_kernel(const Settings& s, F&& f) {
    if (s.compressive_strength_ratio > 0.0) {
      return f(RochaBilinearKernel<true>{s.kink_position, s.kink_force_ratio,
                                         s.compressive_strength_ratio, s.compressive_energy_ratio});
    }
    return f(RochaBilinearKernel<false>{s.kink_position, s.kink_force_ratio, 0.0, 0.0});
  }
};

}  // namespace ldem
