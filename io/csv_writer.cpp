#include "csv_writer.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <utility>

namespace ldem {

namespace {

std::string header_line(const std::vector<std::string>& columns) {
  std::string line;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) line += ',';
    line += columns[i];
  }
  return line + '\n';
}

[[noreturn]] void fail(const std::string& what, const std::filesystem::path& file) {
  const int err = errno;
  std::string msg = "CSV: cannot " + what + " " + file.string();
  if (err != 0) msg += std::string(": ") + std::strerror(err);
  throw std::runtime_error(msg);
}

}  // namespace

CsvSeries CsvSeries::create(const std::filesystem::path& file,
                            const std::vector<std::string>& columns) {
  CsvSeries s;
  s.path_ = file;
  s.columns_ = columns;
  errno = 0;
  s.file_ = std::fopen(file.c_str(), "wb");
  if (!s.file_) fail("create", file);
  const std::string header = header_line(columns);
  if (std::fputs(header.c_str(), s.file_) < 0) fail("write the header of", file);
  return s;
}

CsvSeries CsvSeries::reopen(const std::filesystem::path& file,
                            const std::vector<std::string>& columns, std::int64_t rows) {
  std::string text;
  {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
      throw std::runtime_error("CSV: cannot reopen " + file.string() +
                               ": file missing or unreadable");
    }
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string header = header_line(columns);
  if (text.compare(0, header.size(), header) != 0) {
    throw std::runtime_error("CSV: " + file.string() + " does not start with the header '" +
                             header.substr(0, header.size() - 1) + "'");
  }
  std::size_t end = header.size();
  for (std::int64_t i = 0; i < rows; ++i) {
    const auto nl = text.find('\n', end);
    if (nl == std::string::npos) {
      throw std::runtime_error("CSV: " + file.string() + " has " + std::to_string(i) +
                               " complete rows, fewer than the " + std::to_string(rows) +
                               " expected");
    }
    end = nl + 1;
  }
  std::error_code ec;
  std::filesystem::resize_file(file, end, ec);
  if (ec) throw std::runtime_error("CSV: cannot truncate " + file.string() + ": " + ec.message());
  CsvSeries s;
  s.path_ = file;
  s.columns_ = columns;
  s.rows_ = rows;
  errno = 0;
  s.file_ = std::fopen(file.c_str(), "ab");
  if (!s.file_) fail("reopen", file);
  return s;
}

CsvSeries::~CsvSeries() {
  if (file_) std::fclose(file_);
}

CsvSeries::CsvSeries(CsvSeries&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)),
      path_(std::move(other.path_)),
      columns_(std::move(other.columns_)),
      rows_(std::exchange(other.rows_, 0)) {}

CsvSeries& CsvSeries::operator=(CsvSeries&& other) noexcept {
  if (this != &other) {
    if (file_) std::fclose(file_);
    file_ = std::exchange(other.file_, nullptr);
    path_ = std::move(other.path_);
    columns_ = std::move(other.columns_);
    rows_ = std::exchange(other.rows_, 0);
  }
  return *this;
}

void CsvSeries::append(const std::vector<double>& row) {
  if (!file_) throw std::logic_error("CSV: append to a closed series " + path_.string());
  if (row.size() != columns_.size()) {
    throw std::invalid_argument("CSV: row of " + std::to_string(row.size()) + " values for " +
                                std::to_string(columns_.size()) + " columns in " + path_.string());
  }
  errno = 0;
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (std::fprintf(file_, i ? ",%.17g" : "%.17g", row[i]) < 0) fail("write to", path_);
  }
  if (std::fputc('\n', file_) == EOF) fail("write to", path_);
  ++rows_;
}

void CsvSeries::flush() {
  errno = 0;
  if (file_ && std::fflush(file_) != 0) fail("flush", path_);
}

void CsvSeries::close() {
  if (!file_) return;
  errno = 0;
  const int rc = std::fclose(std::exchange(file_, nullptr));
  if (rc != 0) fail("close", path_);
}

const std::vector<std::string>& energy_columns(bool particles) {
  static const std::vector<std::string> lattice{
      "time", "external_work", "kinetic", "elastic", "damping", "fracture", "balance_error"};
  // Particle runs add their terms at the end, so readers of the lattice columns keep them.
  static const std::vector<std::string> with_particles = [] {
    std::vector<std::string> c = lattice;
    for (const char* name :
         {"rotational_kinetic", "elastic_shear", "elastic_bending", "elastic_twist",
          "contact_elastic", "rotational_damping", "friction", "fracture_modes"}) {
      c.emplace_back(name);
    }
    return c;
  }();
  return particles ? with_particles : lattice;
}

std::vector<double> energy_row(const EnergyLedger& e, bool particles) {
  std::vector<double> row{e.time,    e.external_work, e.kinetic,        e.elastic,
                          e.damping, e.fracture,      e.balance_error()};
  if (particles) {
    row.insert(row.end(),
               {e.rotational_kinetic, e.elastic_shear, e.elastic_bending, e.elastic_twist,
                e.contact_elastic, e.rotational_damping, e.friction, e.fracture_modes});
  }
  return row;
}

std::vector<std::string> reaction_columns(const std::vector<std::string>& motion_names,
                                          const std::vector<std::string>& probe_names) {
  std::vector<std::string> columns{"time"};
  for (const auto& m : motion_names) {
    columns.push_back(m + "_force");
    columns.push_back(m + "_displacement");
  }
  for (const auto& p : probe_names) {
    for (const char* c : {"_ux", "_uy", "_uz"}) columns.push_back(p + c);
  }
  return columns;
}

std::vector<double> reaction_row(const Reading& r, std::size_t motions, std::size_t probes) {
  if (r.reaction.size() != motions || r.displacement.size() != motions + 3 * probes) {
    throw std::invalid_argument("reading with " + std::to_string(r.reaction.size()) +
                                " reactions and " + std::to_string(r.displacement.size()) +
                                " displacements, expected " + std::to_string(motions) + " and " +
                                std::to_string(motions + 3 * probes) + " (M + 3 per probe)");
  }
  std::vector<double> row{r.time};
  row.reserve(1 + 2 * motions + 3 * probes);
  for (std::size_t m = 0; m < motions; ++m) {
    row.push_back(r.reaction[m]);
    row.push_back(r.displacement[m]);
  }
  for (std::size_t i = motions; i < r.displacement.size(); ++i) row.push_back(r.displacement[i]);
  return row;
}

}  // namespace ldem
