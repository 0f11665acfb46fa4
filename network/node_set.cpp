#include "node_set.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ldem {

std::vector<std::uint32_t> select_nodes(const Network& net, const NodeSetSpec& spec,
                                        const std::vector<double>* radius) {
  const auto& nd = net.nodes;
  const std::size_t n = nd.size();
  // Positions are built from integer multiples of the spacing: a relative tolerance well below
  // one spacing and well above round-off.
  const double tol = 1e-6 * (net.spacing > 0.0 ? net.spacing : 1.0);
  std::vector<std::uint32_t> out;
  auto coord = [&](int axis, std::size_t i) {
    return axis == 0 ? nd.x[i] : (axis == 1 ? nd.y[i] : nd.z[i]);
  };
  switch (spec.kind) {
    case NodeSetSpec::Kind::all:
      out.resize(n);
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint32_t>(i);
      break;
    case NodeSetSpec::Kind::face: {
      if (radius != nullptr) {
        // Outermost surface point of each particle along the axis, on the face's side.
        const double sign = spec.side == 0 ? -1.0 : 1.0;
        double extreme = -std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < n; ++i) {
          extreme = std::max(extreme, sign * coord(spec.axis, i) + (*radius)[i]);
        }
        for (std::size_t i = 0; i < n; ++i) {
          if (extreme - (sign * coord(spec.axis, i) + (*radius)[i]) <= 1e-6 * (*radius)[i]) {
            out.push_back(static_cast<std::uint32_t>(i));
          }
        }
        break;
      }
      const double plane = spec.side == 0 ? net.box_min[spec.axis] : net.box_max[spec.axis];
      for (std::size_t i = 0; i < n; ++i) {
        if (std::abs(coord(spec.axis, i) - plane) <= tol)
          out.push_back(static_cast<std::uint32_t>(i));
      }
      break;
    }
    case NodeSetSpec::Kind::box:
      for (std::size_t i = 0; i < n; ++i) {
        bool inside = true;
        for (int d = 0; d < 3; ++d) {
          const double v = coord(d, i);
          inside = inside && v >= spec.min[d] - tol && v <= spec.max[d] + tol;
        }
        if (inside) out.push_back(static_cast<std::uint32_t>(i));
      }
      break;
    case NodeSetSpec::Kind::point: {
      double best = std::numeric_limits<double>::infinity();
      std::size_t arg = n;
      for (std::size_t i = 0; i < n; ++i) {
        const double dx = nd.x[i] - spec.point[0], dy = nd.y[i] - spec.point[1],
                     dz = nd.z[i] - spec.point[2];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 < best) {
          best = d2;
          arg = i;
        }
      }
      if (arg < n) out.push_back(static_cast<std::uint32_t>(arg));
      break;
    }
    case NodeSetSpec::Kind::list:
      out = spec.nodes;
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
      break;
  }
  return out;
}

}  // namespace ldem
