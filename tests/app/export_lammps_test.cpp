// `ldem export-lammps CASE.toml OUT.data`: the exit codes of the project's contract (0 written,
// 2 bad case, 6 file not written) and what it says.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "app_test_support.hpp"

namespace fs = std::filesystem;
using ldem_test::read_text;
using ldem_test::TempDir;

namespace {

struct Result {
  int code = -1;
  std::string out, err;
};

Result export_lammps(const TempDir& dir, const std::string& case_file, const std::string& out,
                     const std::string& extra = "") {
  std::string cmd = "'";
  cmd += LDEM_BINARY;
  cmd += "' export-lammps '" + case_file + "' '" + out + "' " + extra;
  cmd += " > '" + (dir / "stdout").string() + "' 2> '" + (dir / "stderr").string() + "'";
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_text(dir / "stdout");
  r.err = read_text(dir / "stderr");
  return r;
}

const std::string kBlock = std::string(LDEM_SOURCE_DIR) + "/cases/04_block_fracture/case.toml";

}  // namespace

TEST_CASE("export-lammps writes the case's network and says what it left out", "[cli]") {
  TempDir dir;
  const Result r = export_lammps(dir, kBlock, (dir / "block.data").string());
  INFO(r.err);
  REQUIRE(r.code == 0);
  // cases/04: an octant of 6 × 3 × 3 modules with three mirror planes.
  CHECK_THAT(r.out, Catch::Contains("atoms") && Catch::Contains("mirror bars"));
  const std::string data = read_text(dir / "block.data");
  CHECK_THAT(data, Catch::Contains("atom types") && Catch::Contains("Bond Coeffs # harmonic") &&
                       Catch::Contains("Atoms # bond") && Catch::Contains("\nBonds\n"));
}

TEST_CASE("export-lammps: a bad case is exit 2 and names the key", "[cli]") {
  TempDir dir;
  const Result missing =
      export_lammps(dir, (dir / "none.toml").string(), (dir / "x.data").string());
  CHECK(missing.code == 2);
  CHECK_THAT(missing.err, Catch::Contains("none.toml"));
  const Result bad =
      export_lammps(dir, kBlock, (dir / "x.data").string(), "--set lattice.spacing=-1");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Catch::Contains("spacing"));
  CHECK(!fs::exists(dir / "x.data"));
}

TEST_CASE("export-lammps: a file that cannot be written is exit 6 and names it", "[cli]") {
  TempDir dir;
  const fs::path out = dir / "no_such_folder" / "block.data";
  const Result r = export_lammps(dir, kBlock, out.string());
  CHECK(r.code == 6);
  CHECK_THAT(r.err, Catch::Contains(out.string()) && Catch::Contains("not written"));
}
