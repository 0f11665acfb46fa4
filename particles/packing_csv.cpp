#include "packing_csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace ldem {

void write_packing_csv(const Packing& p, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  if (p.dimension == 2) out << "# dimension = 2\n";
  out << "x,y,z,r\n";
  char line[128];
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g\n", p.x[i], p.y[i], p.z[i],
                  p.radius[i]);
    out << line;
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

namespace {
std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}
}  // namespace

Packing read_packing_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open for reading");
  static const char* const names[4] = {"x", "y", "z", "r"};
  Packing p;
  p.dimension = 3;
  bool header_seen = false;
  std::string line;
  std::size_t line_number = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(line_number) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_number;
    const std::string_view text = trim(line);
    if (text.empty()) continue;
    if (text.front() == '#') {
      if (text.find("dimension") != std::string_view::npos) {
        if (text.find('2') != std::string_view::npos)
          p.dimension = 2;
        else if (text.find('3') != std::string_view::npos)
          p.dimension = 3;
        else
          fail("the dimension comment must say 2 or 3");
      }
      continue;
    }
    std::vector<std::string_view> fields;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = text.find(',', start);
      fields.push_back(
          trim(text.substr(start, comma == std::string_view::npos ? text.npos : comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (!header_seen) {
      if (fields.size() != 4 || fields[0] != "x" || fields[1] != "y" || fields[2] != "z" ||
          fields[3] != "r") {
        fail("expected the header line \"x,y,z,r\", got \"" + std::string(text) + "\"");
      }
      header_seen = true;
      continue;
    }
    if (fields.size() != 4) {
      fail("expected 4 columns (x,y,z,r), got " + std::to_string(fields.size()));
    }
    double v[4];
    for (int c = 0; c < 4; ++c) {
      const std::string_view f = fields[static_cast<std::size_t>(c)];
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v[c]);
      if (ec != std::errc() || end != f.data() + f.size() || f.empty() || !std::isfinite(v[c])) {
        fail("column " + std::to_string(c + 1) + " (" + names[c] + "): \"" + std::string(f) +
             "\" is not a finite number");
      }
    }
    if (!(v[3] > 0.0)) {
      std::ostringstream os;
      os << "column 4 (r): radius must be > 0, got " << v[3];
      fail(os.str());
    }
    if (p.dimension == 2 && v[2] != 0.0) {
      fail("column 3 (z): a 2D packing needs z = 0, got " + std::string(fields[2]));
    }
    p.add(v[0], v[1], v[2], v[3]);
  }
  if (!header_seen) {
    line_number = 0;
    fail("no header line \"x,y,z,r\"");
  }
  return p;
}

}  // namespace ldem
