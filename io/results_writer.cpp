#include "results_writer.hpp"

#include <fmt/format.h>

#include <array>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "csv_writer.hpp"
#include "hdf5_file.hpp"
#include "output_error.hpp"

#ifndef LDEM_VERSION
#define LDEM_VERSION "0.1.0"
#endif

namespace ldem {

namespace {

constexpr const char* kH5Name = "results.h5";
constexpr const char* kXdmfName = "results.xdmf";
constexpr hsize_t kSeriesChunkRows = 1024;  // energy and reaction rows per chunk
constexpr hsize_t kTimeChunkRows = 64;      // snapshot times and steps per chunk

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) s += ',';
    s += names[i];
  }
  return s;
}

std::vector<std::string> displacement_names(const RunMetadata& meta) {
  std::vector<std::string> names = meta.motion_names;
  for (const auto& p : meta.probe_names) {
    for (const char* c : {"_ux", "_uy", "_uz"}) names.push_back(p + c);
  }
  return names;
}

void write_root_attributes(h5::File& f, const RunMetadata& meta) {
  f.write_attribute("/", "ldem_version", std::string(LDEM_VERSION));
  f.write_attribute("/", "case_name", meta.case_name);
  f.write_attribute("/", "spacing", meta.spacing);
  f.write_attribute("/", "time_step", meta.time_step);
  f.write_attribute("/", "critical_time_step", meta.critical_time_step);
}

[[noreturn]] void mismatch(const std::filesystem::path& file, const std::string& what,
                           std::uint64_t found, std::uint64_t expected) {
  throw std::runtime_error(
      fmt::format("{}: {} is {}, the restarted run has {}", file.string(), what, found, expected));
}

void write_text_atomically(const std::filesystem::path& file, const std::string& text) {
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + ": " + ec.message());
}

// A failure to write results.h5 or results.xdmf (HDF5's or the file system's) is an OutputError:
// the run stops with exit code 6 (docs/results_format.md, "Exit codes").
[[noreturn]] void throw_output_error(const std::runtime_error& e) {
  if (dynamic_cast<const OutputError*>(&e) != nullptr) throw;
  throw OutputError(e.what());
}

}  // namespace

struct ResultsWriter::Impl {
  std::filesystem::path dir;
  h5::File file;  // declared first: closed after every dataset below
  std::size_t nodes = 0, bars = 0, motions = 0, probes = 0;
  bool particles = false;
  h5::Extendible snap_time, snap_step, snap_displacement, snap_velocity, snap_damage,
      snap_max_strain;
  h5::Extendible snap_stress;          // particles only: the virial stress, n × 6
  std::vector<h5::Extendible> energy;  // one per energy_columns(m.particles)
  h5::Extendible reac_time, reac_force, reac_displacement;
  std::vector<double> times;        // of the snapshots, for the XDMF
  std::vector<std::int64_t> steps;  // of the snapshots
  ResultsCounts counts;

  [[nodiscard]] std::vector<h5::Extendible*> snapshot_sets() {
    std::vector<h5::Extendible*> sets{&snap_time,     &snap_step,   &snap_displacement,
                                      &snap_velocity, &snap_damage, &snap_max_strain};
    if (particles) sets.push_back(&snap_stress);
    return sets;
  }
  [[nodiscard]] std::vector<h5::Extendible*> reading_sets() {
    return {&reac_time, &reac_force, &reac_displacement};
  }
  void check_open() const {
    if (!file.is_open()) {
      throw std::logic_error("ResultsWriter: " + (dir / kH5Name).string() + " is closed");
    }
  }
};

ResultsWriter::ResultsWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ResultsWriter::~ResultsWriter() = default;
ResultsWriter::ResultsWriter(ResultsWriter&&) noexcept = default;
ResultsWriter& ResultsWriter::operator=(ResultsWriter&&) noexcept = default;

ResultsWriter::Impl& ResultsWriter::impl() const {
  if (!impl_) throw std::logic_error("ResultsWriter: use of a moved-from writer");
  return *impl_;
}

ResultsWriter::ResultsWriter(const std::filesystem::path& dir, const Network& net,
                             const RunMetadata& meta) try
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.dir = dir;
  m.nodes = net.nodes.size();
  m.bars = net.bars.size();
  m.particles = !meta.particle_radius.empty();
  m.motions = meta.motion_names.size();
  m.probes = meta.probe_names.size();
  std::filesystem::create_directories(dir);
  std::error_code ec;
  std::filesystem::remove(dir / kXdmfName, ec);  // a stale one would point at missing rows
  m.file = h5::File::create(dir / kH5Name, h5::File::Locking::off);
  h5::File& f = m.file;
  write_root_attributes(f, meta);

  const std::size_t n = m.nodes, b = m.bars;
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    xyz[3 * i] = net.nodes.x[i];
    xyz[3 * i + 1] = net.nodes.y[i];
    xyz[3 * i + 2] = net.nodes.z[i];
  }
  f.write("/geometry/reference_position", xyz.data(), {n, 3});
  f.write("/geometry/mass", net.nodes.mass);
  if (m.particles) f.write("/geometry/radius", meta.particle_radius);

  std::vector<std::uint32_t> ends(2 * b);
  std::vector<std::uint8_t> kind(b), initially_broken(b, 0);
  for (std::size_t i = 0; i < b; ++i) {
    ends[2 * i] = net.bars.node_a[i];
    ends[2 * i + 1] = net.bars.node_b[i];
    kind[i] = static_cast<std::uint8_t>(net.bars.kind[i]);
  }
  // Bars that start broken (a notch), by the network's law (law_registry.hpp).
  visit_bar_law(net.bars.law_settings, [&](const auto& law) {
    for (std::size_t i = 0; i < b && i < net.initial_max_strain.size(); ++i) {
      const auto bar =
          law.at(net.bars.stiffness[i], net.bars.peak_strain[i], net.bars.ultimate_strain[i]);
      if (bar.broken(BarHistory{net.initial_max_strain[i], 0.0})) initially_broken[i] = 1;
    }
  });
  f.write("/bars/connectivity", ends.data(), {b, 2});
  f.write("/bars/kind", kind);
  f.write("/bars/rest_length", net.bars.rest_length);
  f.write("/bars/stiffness", net.bars.stiffness);
  f.write("/bars/peak_strain", net.bars.peak_strain);
  f.write("/bars/ultimate_strain", net.bars.ultimate_strain);
  f.write("/bars/fracture_area", net.bars.fracture_area);
  f.write("/bars/initially_broken", initially_broken);
  // The law the stiffness, peak_strain and ultimate_strain columns belong to.
  f.write_attribute("/bars", "law", std::string(bar_law_name(net.bars.law_settings)));

  m.snap_time = f.create_extendible<double>("/snapshots/time", {}, kTimeChunkRows);
  m.snap_step = f.create_extendible<std::int64_t>("/snapshots/step", {}, kTimeChunkRows);
  m.snap_displacement = f.create_extendible<double>("/snapshots/displacement", {n, 3}, 1);
  m.snap_velocity = f.create_extendible<double>("/snapshots/velocity", {n, 3}, 1);
  m.snap_damage = f.create_extendible<double>("/snapshots/damage", {b}, 1);
  m.snap_max_strain = f.create_extendible<double>("/snapshots/max_strain", {b}, 1);
  if (m.particles) {
    m.snap_stress = f.create_extendible<double>("/snapshots/stress", {n, 6}, 1);
    f.write_attribute("/snapshots/stress", "components", "xx xy xz yy yz zz");
  }
  for (const auto& c : energy_columns(m.particles)) {
    m.energy.push_back(f.create_extendible<double>("/energy/" + c, {}, kSeriesChunkRows));
  }
  m.reac_time = f.create_extendible<double>("/reactions/time", {}, kSeriesChunkRows);
  m.reac_force = f.create_extendible<double>("/reactions/force", {m.motions}, kSeriesChunkRows);
  m.reac_displacement = f.create_extendible<double>("/reactions/displacement",
                                                    {m.motions + 3 * m.probes}, kSeriesChunkRows);
  f.write_attribute("/reactions/force", "names", join(meta.motion_names));
  f.write_attribute("/reactions/displacement", "names", join(displacement_names(meta)));
  f.flush();
} catch (const std::runtime_error& failure) {
  throw_output_error(failure);
}

ResultsWriter ResultsWriter::reopen(const std::filesystem::path& dir, const Network& net,
                                    const RunMetadata& meta, const ResultsCounts& counts) {
  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
  m.dir = dir;
  m.nodes = net.nodes.size();
  m.bars = net.bars.size();
  m.particles = !meta.particle_radius.empty();
  m.motions = meta.motion_names.size();
  m.probes = meta.probe_names.size();
  const std::filesystem::path path = dir / kH5Name;
  m.file = h5::File::open(path, h5::File::Mode::read_write, h5::File::Locking::off);
  h5::File& f = m.file;

  const auto xyz = f.dims("/geometry/reference_position");
  if (xyz.size() != 2 || xyz[1] != 3) throw std::runtime_error(path.string() + ": bad geometry");
  if (xyz[0] != m.nodes) mismatch(path, "the node count", xyz[0], m.nodes);
  const auto ends = f.dims("/bars/connectivity");
  if (ends.size() != 2 || ends[1] != 2) throw std::runtime_error(path.string() + ": bad bars");
  if (ends[0] != m.bars) mismatch(path, "the bar count", ends[0], m.bars);

  m.snap_time = f.open_extendible("/snapshots/time");
  m.snap_step = f.open_extendible("/snapshots/step");
  m.snap_displacement = f.open_extendible("/snapshots/displacement");
  m.snap_velocity = f.open_extendible("/snapshots/velocity");
  m.snap_damage = f.open_extendible("/snapshots/damage");
  m.snap_max_strain = f.open_extendible("/snapshots/max_strain");
  if (m.particles) m.snap_stress = f.open_extendible("/snapshots/stress");
  for (const auto& c : energy_columns(m.particles))
    m.energy.push_back(f.open_extendible("/energy/" + c));
  m.reac_time = f.open_extendible("/reactions/time");
  m.reac_force = f.open_extendible("/reactions/force");
  m.reac_displacement = f.open_extendible("/reactions/displacement");
  if (m.reac_force.row_size() != m.motions) {
    mismatch(path, "the number of prescribed motions", m.reac_force.row_size(), m.motions);
  }
  if (m.reac_displacement.row_size() != m.motions + 3 * m.probes) {
    mismatch(path, "the number of displacement columns (motions + 3 per probe)",
             m.reac_displacement.row_size(), m.motions + 3 * m.probes);
  }
  if (m.snap_displacement.row_size() != 3 * m.nodes || m.snap_damage.row_size() != m.bars ||
      m.snap_max_strain.row_size() != m.bars || m.snap_velocity.row_size() != 3 * m.nodes) {
    throw std::runtime_error(path.string() + ": snapshot datasets do not match the network");
  }

  auto cut = [&](h5::Extendible& e, std::int64_t rows) {
    if (rows < 0 || e.rows() < static_cast<hsize_t>(rows)) {
      throw std::runtime_error(fmt::format("{}: {} has {} rows, the checkpoint expects {}",
                                           path.string(), e.name(), e.rows(), rows));
    }
    e.truncate(static_cast<hsize_t>(rows));
  };
  for (h5::Extendible* e : m.snapshot_sets()) cut(*e, counts.snapshots);
  for (h5::Extendible& e : m.energy) cut(e, counts.energy_rows);
  for (h5::Extendible* e : m.reading_sets()) cut(*e, counts.reading_rows);
  m.counts = counts;
  m.times = f.read<double>("/snapshots/time");
  m.steps = f.read<std::int64_t>("/snapshots/step");
  write_root_attributes(f, meta);
  f.write_attribute("/reactions/force", "names", join(meta.motion_names));
  f.write_attribute("/reactions/displacement", "names", join(displacement_names(meta)));
  f.flush();

  ResultsWriter w(std::move(impl));
  if (counts.snapshots > 0) {
    w.write_xdmf();
  } else {
    std::error_code ec;
    std::filesystem::remove(dir / kXdmfName, ec);
  }
  return w;
}

void ResultsWriter::write_snapshot(const State& s, const Network& net,
                                   const std::vector<double>& damage,
                                   const std::vector<double>& particle_stress) try {
  Impl& m = impl();
  m.check_open();
  const std::size_t n = m.nodes, b = m.bars;
  if (net.nodes.size() != n || net.bars.size() != b || s.x.size() != n || s.y.size() != n ||
      s.z.size() != n || s.vx.size() != n || s.vy.size() != n || s.vz.size() != n ||
      s.max_strain.size() != b || damage.size() != b ||
      particle_stress.size() != (m.particles ? 6 * n : 0)) {
    throw std::invalid_argument(fmt::format(
        "ResultsWriter::write_snapshot: sizes do not match the {} nodes and {} bars of {}", n, b,
        (m.dir / kH5Name).string()));
  }
  std::vector<double> buffer(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    buffer[3 * i] = s.x[i] - net.nodes.x[i];
    buffer[3 * i + 1] = s.y[i] - net.nodes.y[i];
    buffer[3 * i + 2] = s.z[i] - net.nodes.z[i];
  }
  m.snap_time.append(&s.time);
  m.snap_step.append(&s.step);
  m.snap_displacement.append(buffer.data());
  for (std::size_t i = 0; i < n; ++i) {
    buffer[3 * i] = s.vx[i];
    buffer[3 * i + 1] = s.vy[i];
    buffer[3 * i + 2] = s.vz[i];
  }
  m.snap_velocity.append(buffer.data());
  m.snap_damage.append(damage.data());
  m.snap_max_strain.append(s.max_strain.data());
  if (m.particles) {
    // Voigt (xx, yy, zz, yz, zx, xy) → XDMF's Tensor6 order (xx, xy, xz, yy, yz, zz).
    std::vector<double> t(6 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const double* v = particle_stress.data() + 6 * i;
      double* o = t.data() + 6 * i;
      o[0] = v[0];
      o[1] = v[5];
      o[2] = v[4];
      o[3] = v[1];
      o[4] = v[3];
      o[5] = v[2];
    }
    m.snap_stress.append(t.data());
  }
  m.times.push_back(s.time);
  m.steps.push_back(s.step);
  ++m.counts.snapshots;
  m.file.flush();
  write_xdmf();
} catch (const std::runtime_error& failure) {
  throw_output_error(failure);
}

void ResultsWriter::write_energy(const EnergyLedger& e) try {
  Impl& m = impl();
  m.check_open();
  const std::vector<double> row = energy_row(e, m.particles);
  for (std::size_t c = 0; c < row.size(); ++c) m.energy[c].append(&row[c]);
  ++m.counts.energy_rows;
} catch (const std::runtime_error& failure) {
  throw_output_error(failure);
}

void ResultsWriter::write_reading(const Reading& r) try {
  Impl& m = impl();
  m.check_open();
  if (r.reaction.size() != m.motions || r.displacement.size() != m.motions + 3 * m.probes) {
    throw std::invalid_argument(fmt::format(
        "ResultsWriter::write_reading: {} reactions and {} displacements, expected {} and {} "
        "(motions + 3 per probe)",
        r.reaction.size(), r.displacement.size(), m.motions, m.motions + 3 * m.probes));
  }
  m.reac_time.append(&r.time);
  m.reac_force.append(r.reaction.data());
  m.reac_displacement.append(r.displacement.data());
  ++m.counts.reading_rows;
} catch (const std::runtime_error& failure) {
  throw_output_error(failure);
}

void ResultsWriter::write_final_state(const State& s) try {
  Impl& m = impl();
  m.check_open();
  if (s.max_strain.size() != m.bars || s.break_time.size() != m.bars) {
    throw std::invalid_argument(
        fmt::format("ResultsWriter::write_final_state: {} max strains and {} break times for {} "
                    "bars",
                    s.max_strain.size(), s.break_time.size(), m.bars));
  }
  m.file.write("/state/max_strain", s.max_strain);
  m.file.write("/state/break_time", s.break_time);
} catch (const std::runtime_error& failure) {
  throw_output_error(failure);
}

void ResultsWriter::flush() try {
  Impl& m = impl();
  m.check_open();
  m.file.flush();
} catch (const std::runtime_error& failure) {
  throw_output_error(failure);
}

void ResultsWriter::close() {
  Impl& m = impl();
  if (!m.file.is_open()) return;
  for (h5::Extendible* e : m.snapshot_sets()) *e = h5::Extendible();
  for (h5::Extendible* e : m.reading_sets()) *e = h5::Extendible();
  m.energy.clear();
  // Closed even if the flush fails (a full disk), so HDF5 holds no half-closed file; the first
  // failure is reported.
  std::string failure;
  try {
    m.file.flush();
  } catch (const std::runtime_error& e) {
    failure = e.what();
  }
  try {
    m.file.close();
  } catch (const std::runtime_error& e) {
    if (failure.empty()) failure = e.what();
  }
  if (!failure.empty()) throw OutputError(failure);
}

ResultsCounts ResultsWriter::counts() const {
  return impl().counts;
}

std::filesystem::path ResultsWriter::path() const {
  return impl().dir / kH5Name;
}

void ResultsWriter::write_xdmf() const try {
  const Impl& m = impl();
  if (m.times.empty()) return;
  write_text_atomically(m.dir / kXdmfName,
                        results_xdmf(kH5Name, m.nodes, m.bars, m.times, m.steps, m.particles));
} catch (const std::runtime_error& failure) {
  throw_output_error(failure);
}

// XDMF 3 for ParaView's Xdmf3 readers (Xdmf3ReaderS / Xdmf3ReaderT, the default for .xdmf).
// The per-snapshot rows are selected with Xdmf3's hyperslab form of an HDF item,
// "results.h5:/snapshots/damage|start:stride:count:dataspace", which the Xdmf3 library turns
// into a true HDF5 hyperslab read of that one row.  Not ItemType="HyperSlab": the Xdmf3 library
// (XdmfSubset) applies those start/stride/count in Fortran order and reads the whole dataset, so
// ParaView 5.11's Xdmf3 readers show wrong values with it (checked; its legacy Xdmf2 "XDMF
// Reader" gets them right but cannot read the form used here).
std::string results_xdmf(const std::string& h5_name, std::size_t nodes, std::size_t bars,
                         const std::vector<double>& snapshot_times,
                         const std::vector<std::int64_t>& snapshot_steps, bool particles) {
  const std::size_t s_count = snapshot_times.size();
  std::string x;
  x += "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n";
  x += "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n";
  x += "  <Domain>\n";
  x += "    <Grid Name=\"lattice\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < s_count; ++k) {
    const std::int64_t step = k < snapshot_steps.size() ? snapshot_steps[k] : 0;
    x += fmt::format("      <Grid Name=\"snapshot_{}\" GridType=\"Uniform\">\n", k);
    x += fmt::format("        <Information Name=\"step\" Value=\"{}\"/>\n", step);
    x += fmt::format("        <Time Value=\"{}\"/>\n", snapshot_times[k]);
    x += fmt::format(
        "        <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" "
        "NumberOfElements=\"{0}\">\n"
        "          <DataItem Dimensions=\"{0} 2\" NumberType=\"UInt\" Precision=\"4\" "
        "Format=\"HDF\">{1}:/bars/connectivity</DataItem>\n"
        "        </Topology>\n",
        bars, h5_name);
    x += fmt::format(
        "        <Geometry GeometryType=\"XYZ\">\n"
        "          <DataItem Dimensions=\"{0} 3\" NumberType=\"Float\" Precision=\"8\" "
        "Format=\"HDF\">{1}:/geometry/reference_position</DataItem>\n"
        "        </Geometry>\n",
        nodes, h5_name);
    // Row k of an S × N × 3 or S × B dataset, as Xdmf3's own hyperslab form of an HDF item:
    // "file:/dataset|start:stride:count:dataspace" (see the comment above results_xdmf).
    for (const char* name : {"displacement", "velocity"}) {
      x += fmt::format(
          "        <Attribute Name=\"{0}\" AttributeType=\"Vector\" Center=\"Node\">\n"
          "          <DataItem Dimensions=\"{1} 3\" NumberType=\"Float\" Precision=\"8\" "
          "Format=\"HDF\">{4}:/snapshots/{0}|{2} 0 0:1 1 1:1 {1} 3:{3} {1} 3</DataItem>\n"
          "        </Attribute>\n",
          name, nodes, k, s_count, h5_name);
    }
    for (const char* name : {"damage", "max_strain"}) {
      x += fmt::format(
          "        <Attribute Name=\"{0}\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
          "          <DataItem Dimensions=\"{1}\" NumberType=\"Float\" Precision=\"8\" "
          "Format=\"HDF\">{4}:/snapshots/{0}|{2} 0:1 1:1 {1}:{3} {1}</DataItem>\n"
          "        </Attribute>\n",
          name, bars, k, s_count, h5_name);
    }
    x += fmt::format(
        "        <Attribute Name=\"kind\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
        "          <DataItem Dimensions=\"{0}\" NumberType=\"UChar\" Precision=\"1\" "
        "Format=\"HDF\">{1}:/bars/kind</DataItem>\n"
        "        </Attribute>\n",
        bars, h5_name);
    x += "      </Grid>\n";
  }
  x += "    </Grid>\n";
  if (particles) {
    // The particles as points with their radius (ParaView: Glyph, sphere scaled by radius),
    // moving with the displacement of each snapshot.
    x += "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t k = 0; k < s_count; ++k) {
      x += fmt::format("      <Grid Name=\"particles_{}\" GridType=\"Uniform\">\n", k);
      x += fmt::format("        <Time Value=\"{}\"/>\n", snapshot_times[k]);
      x += fmt::format(
          "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{0}\"/>\n"
          "        <Geometry GeometryType=\"XYZ\">\n"
          "          <DataItem Dimensions=\"{0} 3\" NumberType=\"Float\" Precision=\"8\" "
          "Format=\"HDF\">{1}:/geometry/reference_position</DataItem>\n"
          "        </Geometry>\n"
          "        <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n"
          "          <DataItem Dimensions=\"{0}\" NumberType=\"Float\" Precision=\"8\" "
          "Format=\"HDF\">{1}:/geometry/radius</DataItem>\n"
          "        </Attribute>\n"
          "        <Attribute Name=\"displacement\" AttributeType=\"Vector\" Center=\"Node\">\n"
          "          <DataItem Dimensions=\"{0} 3\" NumberType=\"Float\" Precision=\"8\" "
          "Format=\"HDF\">{1}:/snapshots/displacement|{2} 0 0:1 1 1:1 {0} 3:{3} {0} 3</DataItem>\n"
          "        </Attribute>\n"
          "        <Attribute Name=\"stress\" AttributeType=\"Tensor6\" Center=\"Node\">\n"
          "          <DataItem Dimensions=\"{0} 6\" NumberType=\"Float\" Precision=\"8\" "
          "Format=\"HDF\">{1}:/snapshots/stress|{2} 0 0:1 1 1:1 {0} 6:{3} {0} 6</DataItem>\n"
          "        </Attribute>\n",
          nodes, h5_name, k, s_count);
      x += "      </Grid>\n";
    }
    x += "    </Grid>\n";
  }
  x += "  </Domain>\n";
  x += "</Xdmf>\n";
  return x;
}

}  // namespace ldem
