#include "lammps_export.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "output_error.hpp"

namespace ldem {
namespace {

bool exported(const Network& net, std::size_t b) {
  if (b >= net.first_mirror_bar()) return false;
  const double start = b < net.initial_max_strain.size() ? net.initial_max_strain[b] : 0.0;
  return !(start > 0.0 && start >= net.bars.ultimate_strain[b]);
}

std::uint64_t bits_of(double v) {
  std::uint64_t u = 0;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

struct PairHash {
  std::size_t operator()(const std::pair<std::uint64_t, std::uint64_t>& p) const {
    return static_cast<std::size_t>(p.first * 0x9e3779b97f4a7c15ull ^
                                    (p.second + 0x632be59bd9b4e019ull));
  }
};

// Types numbered from 1 in order of first appearance.
struct Types {
  std::map<double, std::size_t> atom;            // mass → type
  std::vector<std::size_t> atom_type;            // per node
  std::vector<double> mass;                      // per type − 1
  std::vector<std::size_t> bond_type;            // per bar (0: not exported)
  std::vector<std::pair<double, double>> coeff;  // (K, r0) per type − 1
};

Types classify(const Network& net, LammpsExport& counts) {
  Types t;
  const std::size_t n = net.nodes.size();
  t.atom_type.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double m = net.nodes.mass[i];
    auto [it, added] = t.atom.emplace(m, t.mass.size() + 1);
    if (added) {
      t.mass.push_back(m);
      if (t.mass.size() > kLammpsMaxAtomTypes) {
        throw std::invalid_argument(fmt::format(
            "export-lammps: the network has more than {} distinct node masses (a graded or random "
            "density field?); LAMMPS atom_style bond keeps one mass per atom type and sizes its "
            "type-pair arrays by their square",
            kLammpsMaxAtomTypes));
      }
    }
    t.atom_type[i] = it->second;
  }
  std::unordered_map<std::pair<std::uint64_t, std::uint64_t>, std::size_t, PairHash> bond;
  const Bars& bars = net.bars;
  t.bond_type.assign(bars.size(), 0);
  for (std::size_t b = 0; b < bars.size(); ++b) {
    if (b >= net.first_mirror_bar()) {
      ++counts.mirror_bars;
      continue;
    }
    if (!exported(net, b)) {
      ++counts.broken_bars;
      continue;
    }
    const double r0 = bars.rest_length[b];
    const double k = bars.stiffness[b] / (2.0 * r0);  // E = K·(r − r0)², 2K = EA/L0
    auto [it, added] = bond.emplace(std::make_pair(bits_of(k), bits_of(r0)), t.coeff.size() + 1);
    if (added) t.coeff.emplace_back(k, r0);
    t.bond_type[b] = it->second;
    ++counts.bonds;
  }
  counts.atoms = n;
  counts.atom_types = t.mass.size();
  counts.bond_types = t.coeff.size();
  return t;
}

// A file written in large blocks; every failure becomes an OutputError naming the file.
class DataFile {
 public:
  explicit DataFile(const std::string& path) : path_(path), f_(std::fopen(path.c_str(), "w")) {
    if (f_ == nullptr) fail("cannot open it for writing");
  }
  ~DataFile() {
    if (f_ != nullptr) {  // an exception left it half written
      std::fclose(f_);
      remove_partial();
    }
  }
  DataFile(const DataFile&) = delete;
  DataFile& operator=(const DataFile&) = delete;
  fmt::memory_buffer& buffer() { return buf_; }
  void flush_if_full() {
    if (buf_.size() >= (std::size_t{1} << 22)) flush();
  }
  void close() {
    flush();
    std::FILE* f = f_;
    f_ = nullptr;
    if (std::fclose(f) != 0) {
      const int e = errno;
      remove_partial();
      errno = e;
      fail("closing it failed");
    }
  }

 private:
  // Only a regular file: the path may name a device (e.g. /dev/null) that must stay.
  void remove_partial() const {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path_, ec)) std::filesystem::remove(path_, ec);
  }
  void flush() {
    if (buf_.size() != 0 && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size()) {
      fail("writing it failed");
    }
    buf_.clear();
  }
  [[noreturn]] void fail(const char* what) const {
    throw OutputError(fmt::format("{}: {} ({}): the LAMMPS data file was not written", path_, what,
                                  std::strerror(errno)));
  }
  std::string path_;
  std::FILE* f_;
  fmt::memory_buffer buf_;
};

}  // namespace

LammpsExport lammps_counts(const Network& net) {
  LammpsExport counts;
  (void)classify(net, counts);
  return counts;
}

LammpsExport write_lammps_data(const Network& net, const std::string& path,
                               const std::string& title) {
  LammpsExport counts;
  const Types t = classify(net, counts);
  // The box holds the nodes with a margin of one bar length: LAMMPS loses atoms that leave a
  // fixed box (bench/lammps_compare.sh uses shrink-wrapped boundaries anyway).
  double margin = net.spacing;
  for (int d = 0; d < 3; ++d) margin = std::max(margin, 1e-3 * (net.box_max[d] - net.box_min[d]));
  if (!(margin > 0.0)) margin = 1.0;

  DataFile file(path);
  auto& out = file.buffer();
  auto w = std::back_inserter(out);
  fmt::format_to(w,
                 "LAMMPS data file: {} (ldem export-lammps; units si, atom_style bond, "
                 "bond_style harmonic with K = EA/(2 L0), r0 = L0; {} broken and {} mirror bars "
                 "left out)\n\n",
                 title, counts.broken_bars, counts.mirror_bars);
  fmt::format_to(w, "{} atoms\n{} atom types\n{} bonds\n{} bond types\n\n", counts.atoms,
                 counts.atom_types, counts.bonds, counts.bond_types);
  const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    fmt::format_to(w, "{} {} {}lo {}hi\n", net.box_min[d] - margin, net.box_max[d] + margin,
                   axis[d], axis[d]);
  }
  fmt::format_to(w, "\nMasses\n\n");
  for (std::size_t i = 0; i < t.mass.size(); ++i) fmt::format_to(w, "{} {}\n", i + 1, t.mass[i]);
  fmt::format_to(w, "\nBond Coeffs # harmonic\n\n");
  for (std::size_t i = 0; i < t.coeff.size(); ++i) {
    fmt::format_to(w, "{} {} {}\n", i + 1, t.coeff[i].first, t.coeff[i].second);
    file.flush_if_full();
  }
  fmt::format_to(w, "\nAtoms # bond\n\n");
  const Nodes& X = net.nodes;
  for (std::size_t i = 0; i < X.size(); ++i) {
    fmt::format_to(w, "{} 1 {} {} {} {}\n", i + 1, t.atom_type[i], X.x[i], X.y[i], X.z[i]);
    file.flush_if_full();
  }
  fmt::format_to(w, "\nBonds\n\n");
  std::size_t id = 0;
  for (std::size_t b = 0; b < net.bars.size(); ++b) {
    if (t.bond_type[b] == 0) continue;
    fmt::format_to(w, "{} {} {} {}\n", ++id, t.bond_type[b], net.bars.node_a[b] + std::size_t{1},
                   net.bars.node_b[b] + std::size_t{1});
    file.flush_if_full();
  }
  file.close();
  return counts;
}

}  // namespace ldem
