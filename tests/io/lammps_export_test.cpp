// `ldem export-lammps` writes a network as a LAMMPS data file (io/lammps_export.hpp): read back,
// the file must hold the network's atoms, masses, bonds, rest lengths and stiffnesses exactly.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/lammps_export.hpp"
#include "io/output_error.hpp"
#include "lattice/cubic_lattice.hpp"
#include "tests/test_models.hpp"

using namespace ldem;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = "/tmp/ldem_lammps_XXXXXX";
    REQUIRE(mkdtemp(tmpl.data()) != nullptr);
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

// What a LAMMPS data file holds, parsed the way read_data reads it: header counts, then sections
// introduced by their keyword line.
struct DataFile {
  std::map<std::string, std::size_t> header;  // "atoms", "bonds", "atom types", "bond types"
  std::map<std::size_t, double> mass;         // type → mass
  std::map<std::size_t, std::pair<double, double>> coeff;  // bond type → (K, r0)
  struct Atom {
    std::size_t type;
    double x, y, z;
  };
  std::map<std::size_t, Atom> atoms;
  struct Bond {
    std::size_t type, a, b;
  };
  std::vector<std::pair<std::size_t, Bond>> bonds;  // in file order
  double lo[3]{}, hi[3]{};
};

DataFile parse(const fs::path& file) {
  std::ifstream in(file);
  REQUIRE(in);
  DataFile d;
  std::string line, section;
  std::getline(in, line);  // title
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::string keyword = line.substr(0, line.find(" #"));
    if (keyword == "Masses" || keyword == "Bond Coeffs" || keyword == "Atoms" ||
        keyword == "Bonds") {
      section = keyword;
      continue;
    }
    std::istringstream s(line);
    if (section.empty()) {
      std::string a, b, c, e;
      s >> a >> b >> c;
      if (b == "atoms" || b == "bonds") {
        d.header[b] = std::stoull(a);
      } else if (c == "types") {
        d.header[b + " types"] = std::stoull(a);
      } else {
        s >> e;
        const int axis = c[0] - 'x';
        d.lo[axis] = std::strtod(a.c_str(), nullptr);
        d.hi[axis] = std::strtod(b.c_str(), nullptr);
      }
    } else if (section == "Masses") {
      std::size_t t = 0;
      std::string m;
      s >> t >> m;
      d.mass[t] = std::strtod(m.c_str(), nullptr);
    } else if (section == "Bond Coeffs") {
      std::size_t t = 0;
      std::string k, r0;
      s >> t >> k >> r0;
      d.coeff[t] = {std::strtod(k.c_str(), nullptr), std::strtod(r0.c_str(), nullptr)};
    } else if (section == "Atoms") {
      std::size_t id = 0, mol = 0;
      DataFile::Atom a{};
      std::string x, y, z;
      s >> id >> mol >> a.type >> x >> y >> z;
      a.x = std::strtod(x.c_str(), nullptr);
      a.y = std::strtod(y.c_str(), nullptr);
      a.z = std::strtod(z.c_str(), nullptr);
      d.atoms[id] = a;
    } else if (section == "Bonds") {
      std::size_t id = 0;
      DataFile::Bond b{};
      s >> id >> b.type >> b.a >> b.b;
      d.bonds.emplace_back(id, b);
    }
  }
  return d;
}

// A small plate with a notch (bars that start broken) and a mirror plane (node-to-plane bars),
// its nodes jittered so that nearly every bar has its own rest length.
LatticeModel notched_mirrored_plate() {
  const double lc = 5e-5;
  LatticeSpec spec = test::box(8, 6, 2, lc);
  NotchSpec notch;
  notch.from = {0.0, 3.5 * lc};
  notch.to = {3.0 * lc, 3.5 * lc};
  spec.notches.push_back(notch);
  spec.symmetry = {{2, 0}};
  MaterialSpec mat = test::pmma();
  mat.position_jitter = 0.02;
  mat.jitter_seed = 3;
  return build_cubic_lattice(spec, mat);
}

}  // namespace

TEST_CASE("export-lammps: the data file read back is the network", "[io]") {
  const LatticeModel m = notched_mirrored_plate();
  const Network& net = m.network;
  REQUIRE(m.notched_bars > 0);
  REQUIRE(m.mirror_bars > 0);
  TempDir dir;
  const fs::path file = dir.path / "plate.data";
  const LammpsExport e = write_lammps_data(net, file.string(), "plate");
  const DataFile d = parse(file);

  // Counts: every node an atom; every bar a bond except the notched and the mirror ones.
  CHECK(e.atoms == net.nodes.size());
  CHECK(e.broken_bars == m.notched_bars);
  CHECK(e.mirror_bars == m.mirror_bars);
  CHECK(e.bonds == net.bars.size() - m.notched_bars - m.mirror_bars);
  CHECK(d.header.at("atoms") == e.atoms);
  CHECK(d.header.at("bonds") == e.bonds);
  CHECK(d.header.at("atom types") == e.atom_types);
  CHECK(d.header.at("bond types") == e.bond_types);
  CHECK(d.atoms.size() == e.atoms);
  CHECK(d.bonds.size() == e.bonds);
  CHECK(d.mass.size() == e.atom_types);
  CHECK(d.coeff.size() == e.bond_types);
  // Boundary corner, edge, face and interior nodes: 1/8 .. 8/8 of ½ρLc³; centres ½ρLc³.
  CHECK(e.atom_types >= 4);

  // Atoms: reference positions and masses, exactly; all inside the box.
  for (std::size_t i = 0; i < net.nodes.size(); ++i) {
    const DataFile::Atom& a = d.atoms.at(i + 1);
    REQUIRE(a.x == net.nodes.x[i]);
    REQUIRE(a.y == net.nodes.y[i]);
    REQUIRE(a.z == net.nodes.z[i]);
    REQUIRE(d.mass.at(a.type) == net.nodes.mass[i]);
    REQUIRE((a.x > d.lo[0] && a.x < d.hi[0] && a.y > d.lo[1] && a.y < d.hi[1] && a.z > d.lo[2] &&
             a.z < d.hi[2]));
  }
  // Bonds, in bar order: the bar's nodes, r0 = L0 and K = EA/(2·L0), exactly.
  std::size_t k = 0;
  for (std::size_t b = 0; b < net.first_mirror_bar(); ++b) {
    if (net.initial_max_strain[b] >= net.bars.ultimate_strain[b]) continue;  // notched
    REQUIRE(k < d.bonds.size());
    const auto& [id, bond] = d.bonds[k++];
    REQUIRE(id == k);
    REQUIRE(bond.a == net.bars.node_a[b] + 1);
    REQUIRE(bond.b == net.bars.node_b[b] + 1);
    const auto [K, r0] = d.coeff.at(bond.type);
    REQUIRE(r0 == net.bars.rest_length[b]);
    REQUIRE(K == net.bars.stiffness[b] / (2.0 * net.bars.rest_length[b]));
  }
  CHECK(k == d.bonds.size());

  // A bond's stiffness in LAMMPS's convention E = K·(r − r0)²: the force at r = r0 + δ is 2K·δ,
  // the bar's (EA/L0)·δ.  K = EA/(2·L0) rounds once and doubling is exact, so 2K is EA/L0 to the
  // bit.
  std::size_t b0 = 0;
  while (net.initial_max_strain[b0] >= net.bars.ultimate_strain[b0]) ++b0;
  const auto [K0, r00] = d.coeff.at(d.bonds.front().second.type);
  CHECK(2.0 * K0 == net.bars.stiffness[b0] / net.bars.rest_length[b0]);
  CHECK(r00 == net.bars.rest_length[b0]);
  CHECK(K0 > 0.0);
}

TEST_CASE("export-lammps: unwritable path is an output error and leaves no file", "[io]") {
  const LatticeModel m = build_cubic_lattice(test::box(2, 2, 2), test::pmma());
  TempDir dir;
  const fs::path missing = dir.path / "no_such_folder" / "out.data";
  CHECK_THROWS_AS(write_lammps_data(m.network, missing.string(), "x"), OutputError);
  CHECK_THROWS_WITH(write_lammps_data(m.network, missing.string(), "x"),
                    Catch::Contains(missing.string()));
  CHECK_THROWS_AS(write_lammps_data(m.network, dir.path.string(), "x"), OutputError);  // a folder
  CHECK(fs::is_directory(dir.path));
}

TEST_CASE("export-lammps: too many distinct node masses are refused", "[io]") {
  Network net;
  for (std::size_t i = 0; i <= kLammpsMaxAtomTypes; ++i) {
    net.nodes.add(static_cast<double>(i), 0.0, 0.0, 1.0 + static_cast<double>(i));
  }
  net.arrange_slabs();
  TempDir dir;
  CHECK_THROWS_WITH(write_lammps_data(net, (dir.path / "x.data").string(), "x"),
                    Catch::Contains("distinct node masses"));
  CHECK(!fs::exists(dir.path / "x.data"));
}
