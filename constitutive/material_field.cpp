// Material fields: constant, linear, tabulated, Weibull random field [docs/theory.md §4].
#include "material_field.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ldem {
namespace {

// Largest CV accepted.  At CV = 3 the shape is γ ≈ 0.41: the density is unbounded at zero and the
// tail so heavy that a few grid values dominate the field; nobody means that for a material.
constexpr double kMaxCv = 3.0;
// Largest random-field grid: 5e7 doubles = 400 MB.  Beyond that the correlation length is
// surely a unit mistake (mm given as m, say).
constexpr double kMaxGridPoints = 5.0e7;

std::string format_value(double v) {
  std::ostringstream os;
  os << std::setprecision(12) << v;
  return os.str();
}

[[noreturn]] void reject(const std::string& what, const std::string& parameter, double value,
                         const std::string& requirement) {
  throw std::invalid_argument(what + ": " + parameter + " = " + format_value(value) + " " +
                              requirement);
}

void require_finite(const std::string& what, const std::string& parameter, double value) {
  if (!std::isfinite(value)) reject(what, parameter, value, "must be finite");
}

void require_axis(const std::string& what, int axis) {
  if (axis < 0 || axis > 2) reject(what, "axis", axis, "must be 0 (x), 1 (y) or 2 (z)");
}

double coordinate(int axis, double x, double y, double z) {
  return axis == 0 ? x : (axis == 1 ? y : z);
}

// Uniform on [0, 1) from the top 53 bits of one engine output: exact in double, and the same on
// every platform because std::mt19937_64's sequence is fixed by the standard.
double uniform_from_bits(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

// Inverse CDF of the Weibull distribution, F(x) = 1 − exp(−(x/β)^γ).  log1p(−u) is ln(1 − u)
// without the cancellation for small u.
double weibull_inverse_cdf(double u, double shape, double scale) {
  return scale * std::pow(-std::log1p(-u), 1.0 / shape);
}

// ln(CV² + 1) of a Weibull law with shape γ = 1/s: ln Γ(1 + 2s) − 2 ln Γ(1 + s), increasing in s.
double log_second_moment_ratio(double s) {
  return std::lgamma(1.0 + 2.0 * s) - 2.0 * std::lgamma(1.0 + s);
}

}  // namespace

double weibull_shape_for_cv(double cv) {
  const std::string what = "weibull field";
  require_finite(what, "cv", cv);
  if (cv <= 0.0 || cv >= kMaxCv) reject(what, "cv", cv, "must lie in (0, 3)");
  // Bisect on s = 1/γ ∈ (0, 10]: the relation is monotonic in s, s = 0 is the deterministic
  // limit (ratio 1) and s = 10 gives CV ≈ 426, far beyond kMaxCv.  Working in s keeps small CVs
  // (large γ) well bracketed; we halve until the bracket cannot shrink in double precision.
  const double target = std::log1p(cv * cv);
  double lo = 0.0, hi = 10.0;
  for (int iteration = 0; iteration < 2000; ++iteration) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (log_second_moment_ratio(mid) < target ? lo : hi) = mid;
  }
  return 1.0 / (0.5 * (lo + hi));
}

double weibull_scale_for_mean(double mean, double shape) {
  const std::string what = "weibull field";
  require_finite(what, "mean", mean);
  require_finite(what, "shape", shape);
  if (mean <= 0.0) reject(what, "mean", mean, "must be positive");
  if (shape <= 0.0) reject(what, "shape", shape, "must be positive");
  return mean / std::tgamma(1.0 + 1.0 / shape);
}

MaterialField::MaterialField(const FieldSpec& spec, const std::array<double, 3>& box_min,
                             const std::array<double, 3>& box_max)
    : spec_(spec) {
  switch (spec.kind) {
    case FieldSpec::Kind::constant:
      require_finite("constant field", "value", spec.value);
      return;
    case FieldSpec::Kind::linear: {
      const std::string what = "linear field";
      require_axis(what, spec.axis);
      require_finite(what, "value_from", spec.value_from);
      require_finite(what, "value_to", spec.value_to);
      require_finite(what, "start", spec.start);
      require_finite(what, "end", spec.end);
      // start > end is allowed (the gradient then runs the other way); start == end is a step,
      // not a linear field.
      if (spec.start == spec.end) reject(what, "end", spec.end, "must differ from start");
      return;
    }
    case FieldSpec::Kind::tabulated: {
      const std::string what = "tabulated field";
      require_axis(what, spec.axis);
      if (spec.positions.size() != spec.values.size()) {
        reject(what, "values size", static_cast<double>(spec.values.size()),
               "must equal positions size " + std::to_string(spec.positions.size()));
      }
      if (spec.positions.size() < 2) {
        reject(what, "positions size", static_cast<double>(spec.positions.size()),
               "must be at least 2");
      }
      for (std::size_t i = 0; i < spec.positions.size(); ++i) {
        require_finite(what, "positions[" + std::to_string(i) + "]", spec.positions[i]);
        require_finite(what, "values[" + std::to_string(i) + "]", spec.values[i]);
        if (i > 0 && !(spec.positions[i] > spec.positions[i - 1])) {
          reject(what, "positions[" + std::to_string(i) + "]", spec.positions[i],
                 "must exceed positions[" + std::to_string(i - 1) +
                     "] = " + format_value(spec.positions[i - 1]) + " (strictly increasing)");
        }
      }
      return;
    }
    case FieldSpec::Kind::weibull:
      break;
  }

  const std::string what = "weibull field";
  require_finite(what, "mean", spec.mean);
  if (spec.mean <= 0.0) reject(what, "mean", spec.mean, "must be positive");
  require_finite(what, "correlation_length", spec.correlation_length);
  if (spec.correlation_length <= 0.0) {
    reject(what, "correlation_length", spec.correlation_length, "must be positive");
  }
  const double shape = weibull_shape_for_cv(spec.cv);
  const double scale = weibull_scale_for_mean(spec.mean, shape);

  spacing_ = spec.correlation_length;
  origin_ = box_min;
  box_max_ = box_max;
  double total = 1.0;
  for (int a = 0; a < 3; ++a) {
    const std::string axis_name = std::string("box_max[") + "xyz"[a] + "]";
    require_finite(what, std::string("box_min[") + "xyz"[a] + "]", box_min[a]);
    require_finite(what, axis_name, box_max[a]);
    const double extent = box_max[a] - box_min[a];
    if (extent < 0.0) reject(what, axis_name, box_max[a], "must not be below box_min");
    // Nodes at box_min + i·spacing up to the first at or past box_max; the 1e-9 slack keeps an
    // extent that is a whole number of spacings (up to round-off) from getting a spare node.
    double n = 1.0;
    if (extent > 0.0) n = std::max(2.0, std::ceil(extent / spacing_ - 1e-9) + 1.0);
    if (n > kMaxGridPoints) {
      reject(what, "correlation_length", spacing_,
             "gives " + format_value(n) + " grid points along one axis (limit 5e7 in all)");
    }
    count_[a] = static_cast<int>(n);
    total *= n;
  }
  if (total > kMaxGridPoints) {
    reject(what, "correlation_length", spacing_,
           "gives " + format_value(total) + " grid points (limit 5e7)");
  }

  // Draw order: x fastest, then y, then z, one engine output per node.
  std::mt19937_64 engine(spec.seed);
  grid_.resize(static_cast<std::size_t>(total));
  for (double& v : grid_) v = weibull_inverse_cdf(uniform_from_bits(engine()), shape, scale);
}

double MaterialField::at(double x, double y, double z) const {
  switch (spec_.kind) {
    case FieldSpec::Kind::constant:
      return spec_.value;
    case FieldSpec::Kind::linear: {
      const double c = coordinate(spec_.axis, x, y, z);
      const double t = std::clamp((c - spec_.start) / (spec_.end - spec_.start), 0.0, 1.0);
      // (1 − t)·a + t·b hits both end values exactly.
      return (1.0 - t) * spec_.value_from + t * spec_.value_to;
    }
    case FieldSpec::Kind::tabulated: {
      const double c = coordinate(spec_.axis, x, y, z);
      const auto& p = spec_.positions;
      const auto& v = spec_.values;
      if (c <= p.front()) return v.front();
      if (c >= p.back()) return v.back();
      const std::size_t i = static_cast<std::size_t>(std::upper_bound(p.begin(), p.end(), c) -
                                                     p.begin());  // p[i-1] ≤ c < p[i]
      const double t = (c - p[i - 1]) / (p[i] - p[i - 1]);
      return (1.0 - t) * v[i - 1] + t * v[i];
    }
    case FieldSpec::Kind::weibull:
      break;
  }

  // Trilinear interpolation in the grid cell holding the (box-clamped) point.
  const std::array<double, 3> point{x, y, z};
  std::array<int, 3> lower{}, upper{};
  std::array<double, 3> frac{};
  for (int a = 0; a < 3; ++a) {
    if (count_[a] == 1) continue;  // flat axis: lower = upper = 0, frac = 0
    const double c = std::clamp(point[a], origin_[a], box_max_[a]);
    const double t = (c - origin_[a]) / spacing_;
    const int cell = std::clamp(static_cast<int>(std::floor(t)), 0, count_[a] - 2);
    lower[a] = cell;
    upper[a] = cell + 1;
    frac[a] = t - cell;
  }
  const auto node = [&](int i, int j, int k) {
    return grid_[static_cast<std::size_t>(i) +
                 static_cast<std::size_t>(count_[0]) *
                     (static_cast<std::size_t>(j) +
                      static_cast<std::size_t>(count_[1]) * static_cast<std::size_t>(k))];
  };
  const auto lerp = [](double a, double b, double f) { return (1.0 - f) * a + f * b; };
  const auto along_x = [&](int j, int k) {
    return lerp(node(lower[0], j, k), node(upper[0], j, k), frac[0]);
  };
  const double near_z = lerp(along_x(lower[1], lower[2]), along_x(upper[1], lower[2]), frac[1]);
  const double far_z = lerp(along_x(lower[1], upper[2]), along_x(upper[1], upper[2]), frac[1]);
  return lerp(near_z, far_z, frac[2]);
}

}  // namespace ldem
