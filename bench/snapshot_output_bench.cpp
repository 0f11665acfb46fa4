// Time per results.h5 snapshot under MPI: the product's gather through rank 0 against a collective
// parallel HDF5 write, on arrays of a ~1e7-bar lattice.  See bench/README.md.
//
//   mpirun -np N snapshot_output_bench [--nodes N] [--bars B] [--repeat R] [--dir D] [--sync]
//                                      [--serial-fill-never]
//
// The data are synthetic columns of the sizes and types a snapshot of results.h5 holds
// (io/results_writer.cpp): per snapshot one row of /snapshots/time (f64), /snapshots/step (i64),
// /snapshots/displacement and /snapshots/velocity (nodes × 3 f64) and /snapshots/damage and
// /snapshots/max_strain (bars f64), in extendible datasets chunked one row per chunk, file lock
// off, H5Fflush after each snapshot, as the product writes them.  Defaults: the 9 824 270 bars and
// 1 424 271 nodes of bench/bar_update_bench's 100 × 100 × 70 block.  Rank r holds a contiguous
// range of nodes (blocks of 2048 shared out by count, as solver/decomposition.hpp does) and of
// bars (in proportion: the cubic lattice's slabs along x give each rank a contiguous bar range).
//
// (a) "gather": the product's way (Simulation::gather_state, driver/run_distributed.cpp).  Each
//     rank packs its 6 node columns (x y z vx vy vz) and 4 bar columns (max_strain, break_time,
//     bar_force, bar_length: what gather_state gathers) into one buffer, MPI_Gatherv to rank 0,
//     which unpacks them into whole columns, forms the damage and the interleaved node rows and
//     appends the rows with the default (sec2) driver.  On one rank there is no gather (as in
//     the product, where `mpirun -np 1` runs as a single process).
// (b) "parallel": every rank forms its own damage and node rows and all write one file together:
//     H5Pset_fapl_mpio, a hyperslab per rank, H5FD_MPIO_COLLECTIVE transfers (time and step from
//     rank 0, the others selecting nothing).  Fill time is "never": parallel HDF5 allocates chunks
//     when the dataset is extended and would otherwise write fill values first.
//
// Both runs write R snapshots into their own file in DIR; then rank 0 reads both files back and
// checks that every dataset is identical bit for bit between them and equal to the generated
// values, and the files are deleted.  Printed per method: the median over the R snapshots of the
// gather (pack + MPI_Gatherv + unpack; 0 for (b)) and of its MPI_Gatherv alone, the preparation
// (damage, interleave), the write (H5Dset_extent + H5Dwrite), the flush, and the total from a
// barrier before to a barrier after, with bytes written and MB/s = bytes written / total.
//
// H5Fflush differs between the drivers: with MPI-IO it syncs the file (MPI_File_sync: fsync), with
// sec2 it only hands HDF5's buffers to the kernel.  --sync makes (a) fsync as well after its
// flush, so both then wait for the disk.
//
// --serial-fill-never gives (a)'s datasets fill time "never" too (the product's have the default,
// "if set").  With the default and a chunk larger than the chunk cache (1 MiB; a snapshot row is
// one chunk of 34-79 MB), HDF5 1.10 brings each new chunk through the cache to write the fill
// value first (H5D__chunk_cacheable): a chunk-sized buffer filled, the data copied in, then
// written.  With "never" it writes the rows straight from the caller's buffer, as the MPI-IO
// driver always does.
//
// Built only when MPI and a parallel HDF5 are found (bench/CMakeLists.txt).  It links that HDF5
// alone (no ldem library: they link the serial one), so (a) runs the same library with its
// default driver, the serial code path.
#include <fmt/core.h>
#include <hdf5.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "snapshot_output_bench: %s\n", what.c_str());
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();
}

void check(herr_t status, const char* what) {
  if (status < 0) fail(fmt::format("HDF5: {} failed", what));
}
hid_t check_id(hid_t id, const char* what) {
  if (id < 0) fail(fmt::format("HDF5: {} failed", what));
  return id;
}

struct Options {
  std::uint64_t nodes = 1'424'271, bars = 9'824'270;
  int repeat = 3;
  std::filesystem::path dir = "/tmp/h5bench";
  bool sync = false;
  bool serial_fill_never = false;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--nodes" && has_value) {
      o.nodes = std::stoull(argv[++i]);
    } else if (a == "--bars" && has_value) {
      o.bars = std::stoull(argv[++i]);
    } else if (a == "--repeat" && has_value) {
      o.repeat = std::stoi(argv[++i]);
    } else if (a == "--dir" && has_value) {
      o.dir = argv[++i];
    } else if (a == "--sync") {
      o.sync = true;
    } else if (a == "--serial-fill-never") {
      o.serial_fill_never = true;
    } else {
      fail("unknown or incomplete option '" + a +
           "' (--nodes N --bars B --repeat R --dir D --sync --serial-fill-never)");
    }
  }
  if (o.nodes == 0 || o.bars == 0 || o.repeat < 1) fail("--nodes, --bars, --repeat must be > 0");
  return o;
}

// A reproducible value for column `column` of entry `i` at snapshot `k` (splitmix64 → [-1, 1)):
// every rank generates its own range, rank 0 the whole for the check.
double value(std::uint64_t column, std::uint64_t k, std::uint64_t i) {
  std::uint64_t z = (k * 16 + column) * 0x9E3779B97F4A7C15ull + i * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
}
// A stand-in for the bar law's damage, formed from max_strain where the bar's state is.
double damage_of(double max_strain) {
  return std::clamp(4.0 * max_strain, 0.0, 1.0);
}

constexpr int kNodeColumns = 6;  // x y z vx vy vz
constexpr int kBarColumns = 4;   // max_strain break_time bar_force bar_length (gather_state)

// One rank's share of the state at snapshot k, as the State's columns hold it.
struct Part {
  std::uint64_t node_begin = 0, node_end = 0, bar_begin = 0, bar_end = 0;
  std::vector<std::vector<double>> node_cols, bar_cols;

  void fill(std::uint64_t k) {
    node_cols.assign(kNodeColumns, std::vector<double>(node_end - node_begin));
    bar_cols.assign(kBarColumns, std::vector<double>(bar_end - bar_begin));
    for (int c = 0; c < kNodeColumns; ++c) {
      for (std::uint64_t i = node_begin; i < node_end; ++i) {
        node_cols[static_cast<std::size_t>(c)][i - node_begin] =
            value(static_cast<std::uint64_t>(c), k, i);
      }
    }
    for (int c = 0; c < kBarColumns; ++c) {
      for (std::uint64_t i = bar_begin; i < bar_end; ++i) {
        bar_cols[static_cast<std::size_t>(c)][i - bar_begin] =
            value(static_cast<std::uint64_t>(kNodeColumns + c), k, i);
      }
    }
  }
};

// Node blocks of 2048 shared out by count (contiguous ranges), bars in proportion.
std::vector<Part> split(const Options& o, int ranks) {
  constexpr std::uint64_t kBlock = 2048;
  const std::uint64_t blocks = (o.nodes + kBlock - 1) / kBlock;
  const auto r = static_cast<std::uint64_t>(ranks);
  if (blocks < r) fail("more ranks than node blocks");
  std::vector<Part> parts(static_cast<std::size_t>(ranks));
  for (std::uint64_t q = 0; q < r; ++q) {
    Part& p = parts[q];
    p.node_begin = std::min(o.nodes, blocks * q / r * kBlock);
    p.node_end = std::min(o.nodes, blocks * (q + 1) / r * kBlock);
    p.bar_begin = static_cast<std::uint64_t>(static_cast<long double>(o.bars) * p.node_begin /
                                             static_cast<long double>(o.nodes));
    p.bar_end = q + 1 == r
                    ? o.bars
                    : static_cast<std::uint64_t>(static_cast<long double>(o.bars) * p.node_end /
                                                 static_cast<long double>(o.nodes));
  }
  return parts;
}

// The six snapshot datasets of results.h5, created as io/hdf5_file.cpp's create_extendible.
struct SnapshotFile {
  hid_t file = -1, time = -1, step = -1, displacement = -1, velocity = -1, damage = -1,
        max_strain = -1;
  std::uint64_t nodes = 0, bars = 0;
  hsize_t rows = 0;

  hid_t extendible(const char* name, hid_t type, std::vector<hsize_t> row_shape, hsize_t chunk_rows,
                   bool fill_never) {
    std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk{chunk_rows};
    for (hsize_t d : row_shape) {
      dims.push_back(d);
      max_dims.push_back(d);
      chunk.push_back(d);
    }
    const hid_t space = check_id(
        H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()), "space");
    const hid_t dcpl = check_id(H5Pcreate(H5P_DATASET_CREATE), "dcpl");
    check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk");
    if (fill_never) check(H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER), "H5Pset_fill_time");
    const hid_t lcpl = check_id(H5Pcreate(H5P_LINK_CREATE), "lcpl");
    check(H5Pset_create_intermediate_group(lcpl, 1), "intermediate groups");
    const hid_t d =
        check_id(H5Dcreate2(file, name, type, space, lcpl, dcpl, H5P_DEFAULT), "H5Dcreate2");
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    H5Sclose(space);
    return d;
  }

  SnapshotFile(const std::filesystem::path& path, bool parallel, bool fill_never, std::uint64_t n,
               std::uint64_t b)
      : nodes(n), bars(b) {
    const hid_t fapl = check_id(H5Pcreate(H5P_FILE_ACCESS), "fapl");
    check(H5Pset_file_locking(fapl, false, true), "H5Pset_file_locking");
    if (parallel) check(H5Pset_fapl_mpio(fapl, MPI_COMM_WORLD, MPI_INFO_NULL), "H5Pset_fapl_mpio");
    file = check_id(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), "H5Fcreate");
    H5Pclose(fapl);
    time = extendible("/snapshots/time", H5T_IEEE_F64LE, {}, 64, fill_never);
    step = extendible("/snapshots/step", H5T_STD_I64LE, {}, 64, fill_never);
    displacement = extendible("/snapshots/displacement", H5T_IEEE_F64LE, {n, 3}, 1, fill_never);
    velocity = extendible("/snapshots/velocity", H5T_IEEE_F64LE, {n, 3}, 1, fill_never);
    damage = extendible("/snapshots/damage", H5T_IEEE_F64LE, {b}, 1, fill_never);
    max_strain = extendible("/snapshots/max_strain", H5T_IEEE_F64LE, {b}, 1, fill_never);
  }
  ~SnapshotFile() {
    for (hid_t d : {time, step, displacement, velocity, damage, max_strain}) H5Dclose(d);
    H5Fclose(file);
  }
  SnapshotFile(const SnapshotFile&) = delete;
  SnapshotFile& operator=(const SnapshotFile&) = delete;

  // H5Dset_extent of every dataset to rows + 1 (collective under MPI-IO).
  void extend() {
    ++rows;
    for (hid_t d : {time, step}) check(H5Dset_extent(d, &rows), "H5Dset_extent");
    for (hid_t d : {displacement, velocity}) {
      const hsize_t dims[3] = {rows, nodes, 3};
      check(H5Dset_extent(d, dims), "H5Dset_extent");
    }
    for (hid_t d : {damage, max_strain}) {
      const hsize_t dims[2] = {rows, bars};
      check(H5Dset_extent(d, dims), "H5Dset_extent");
    }
  }
  // Writes entries [begin, begin + count) of the last row (count 0: this rank writes nothing, as a
  // collective transfer needs every rank's call).  `width` is 3 for node rows, 1 otherwise.
  void write_row(hid_t d, hid_t mem_type, std::uint64_t begin, std::uint64_t count, hsize_t width,
                 const void* data, hid_t dxpl) const {
    const hid_t file_space = check_id(H5Dget_space(d), "H5Dget_space");
    const hsize_t start[3] = {rows - 1, begin, 0}, extent[3] = {1, count, width};
    const hsize_t mem_count = std::max<hsize_t>(count * width, 1);
    const hid_t mem_space = check_id(H5Screate_simple(1, &mem_count, nullptr), "memory space");
    if (count == 0) {
      check(H5Sselect_none(file_space), "H5Sselect_none");
      check(H5Sselect_none(mem_space), "H5Sselect_none");
    } else {
      check(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, extent, nullptr),
            "H5Sselect_hyperslab");
    }
    check(H5Dwrite(d, mem_type, mem_space, file_space, dxpl, data), "H5Dwrite");
    H5Sclose(mem_space);
    H5Sclose(file_space);
  }
};

double now() {
  return MPI_Wtime();
}

struct Timing {
  double gather = 0, mpi = 0, prepare = 0, write = 0, flush = 0, total = 0;
};

// Interleaved node rows (x y z per node) of columns c0..c0+2, and the damage of max_strain.
void prepare_rows(const std::vector<std::vector<double>>& node_cols,
                  const std::vector<double>& max_strain, std::vector<double>& displacement,
                  std::vector<double>& velocity, std::vector<double>& damage) {
  const std::size_t n = node_cols[0].size(), b = max_strain.size();
  displacement.resize(3 * n);
  velocity.resize(3 * n);
  damage.resize(b);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      displacement[3 * i + c] = node_cols[c][i];
      velocity[3 * i + c] = node_cols[3 + c][i];
    }
  }
  for (std::size_t i = 0; i < b; ++i) damage[i] = damage_of(max_strain[i]);
}

// Rank 0's whole State in (a): the columns of every rank at their global places.
struct WholeState {
  std::vector<std::vector<double>> node_cols, bar_cols;
};

// (a) The product's way: pack, MPI_Gatherv to rank 0, unpack the other ranks' parts into rank 0's
// whole columns (which already hold its own part); rank 0 writes.
Timing snapshot_gather(SnapshotFile* f, const std::vector<Part>& parts, int rank, const Part& mine,
                       WholeState& whole, std::uint64_t k, bool sync) {
  const auto ranks = parts.size();
  Timing t;
  if (rank == 0) {
    for (std::size_t c = 0; c < mine.node_cols.size(); ++c) {
      std::copy(mine.node_cols[c].begin(), mine.node_cols[c].end(), whole.node_cols[c].begin());
    }
    for (std::size_t c = 0; c < mine.bar_cols.size(); ++c) {
      std::copy(mine.bar_cols[c].begin(), mine.bar_cols[c].end(), whole.bar_cols[c].begin());
    }
  }
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = now();
  // One rank: no gather, as Simulation::gather_state does nothing for a single process.
  std::vector<int> counts(ranks), displs(ranks);
  int total = 0;
  for (std::size_t q = 0; q < ranks; ++q) {
    const std::uint64_t c = kNodeColumns * (parts[q].node_end - parts[q].node_begin) +
                            kBarColumns * (parts[q].bar_end - parts[q].bar_begin);
    if (c > static_cast<std::uint64_t>(INT32_MAX - total)) fail("gather larger than 2^31 doubles");
    counts[q] = static_cast<int>(c);
    displs[q] = total;
    total += counts[q];
  }
  std::vector<double> all;
  if (ranks > 1) {
    std::vector<double> packed(static_cast<std::size_t>(counts[static_cast<std::size_t>(rank)]));
    double* p = packed.data();
    for (const auto& col : mine.node_cols) p = std::copy(col.begin(), col.end(), p);
    for (const auto& col : mine.bar_cols) p = std::copy(col.begin(), col.end(), p);
    all.resize(rank == 0 ? static_cast<std::size_t>(total) : 0);
    const double before = now();
    MPI_Gatherv(packed.data(), counts[static_cast<std::size_t>(rank)], MPI_DOUBLE, all.data(),
                counts.data(), displs.data(), MPI_DOUBLE, 0, MPI_COMM_WORLD);
    t.mpi = now() - before;
  }
  if (rank == 0) {
    const std::uint64_t n = parts.back().node_end, b = parts.back().bar_end;
    auto& node_cols = whole.node_cols;
    auto& bar_cols = whole.bar_cols;
    for (std::size_t q = 1; q < ranks; ++q) {
      const double* src = all.data() + displs[q];
      const Part& pq = parts[q];
      for (auto& col : node_cols) {
        std::copy_n(src, pq.node_end - pq.node_begin, col.data() + pq.node_begin);
        src += pq.node_end - pq.node_begin;
      }
      for (auto& col : bar_cols) {
        std::copy_n(src, pq.bar_end - pq.bar_begin, col.data() + pq.bar_begin);
        src += pq.bar_end - pq.bar_begin;
      }
    }
    const double t1 = now();
    t.gather = t1 - t0;
    std::vector<double> displacement, velocity, damage;
    prepare_rows(node_cols, bar_cols[0], displacement, velocity, damage);
    const double t2 = now();
    t.prepare = t2 - t1;
    f->extend();
    const double time = static_cast<double>(k) * 1e-6;
    const auto step = static_cast<std::int64_t>(k) * 100;
    f->write_row(f->time, H5T_NATIVE_DOUBLE, 0, 1, 1, &time, H5P_DEFAULT);
    f->write_row(f->step, H5T_NATIVE_INT64, 0, 1, 1, &step, H5P_DEFAULT);
    f->write_row(f->displacement, H5T_NATIVE_DOUBLE, 0, n, 3, displacement.data(), H5P_DEFAULT);
    f->write_row(f->velocity, H5T_NATIVE_DOUBLE, 0, n, 3, velocity.data(), H5P_DEFAULT);
    f->write_row(f->damage, H5T_NATIVE_DOUBLE, 0, b, 1, damage.data(), H5P_DEFAULT);
    f->write_row(f->max_strain, H5T_NATIVE_DOUBLE, 0, b, 1, bar_cols[0].data(), H5P_DEFAULT);
    const double t3 = now();
    t.write = t3 - t2;
    check(H5Fflush(f->file, H5F_SCOPE_GLOBAL), "H5Fflush");
    if (sync) {
      int* fd = nullptr;
      check(H5Fget_vfd_handle(f->file, H5P_DEFAULT, reinterpret_cast<void**>(&fd)),
            "H5Fget_vfd_handle");
      if (fsync(*fd) != 0) fail("fsync failed");
    }
    t.flush = now() - t3;
  }
  MPI_Barrier(MPI_COMM_WORLD);
  t.total = now() - t0;
  return t;
}

// (b) Every rank writes its own hyperslabs of one file, collectively.
Timing snapshot_parallel(SnapshotFile& f, int rank, const Part& mine, std::uint64_t k) {
  Timing t;
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = now();
  std::vector<double> displacement, velocity, damage;
  prepare_rows(mine.node_cols, mine.bar_cols[0], displacement, velocity, damage);
  const double t1 = now();
  t.prepare = t1 - t0;
  const hid_t dxpl = check_id(H5Pcreate(H5P_DATASET_XFER), "dxpl");
  check(H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE), "H5Pset_dxpl_mpio");
  f.extend();
  const double time = static_cast<double>(k) * 1e-6;
  const auto step = static_cast<std::int64_t>(k) * 100;
  const std::uint64_t one = rank == 0 ? 1 : 0;
  const std::uint64_t n = mine.node_end - mine.node_begin, b = mine.bar_end - mine.bar_begin;
  f.write_row(f.time, H5T_NATIVE_DOUBLE, 0, one, 1, &time, dxpl);
  f.write_row(f.step, H5T_NATIVE_INT64, 0, one, 1, &step, dxpl);
  f.write_row(f.displacement, H5T_NATIVE_DOUBLE, mine.node_begin, n, 3, displacement.data(), dxpl);
  f.write_row(f.velocity, H5T_NATIVE_DOUBLE, mine.node_begin, n, 3, velocity.data(), dxpl);
  f.write_row(f.damage, H5T_NATIVE_DOUBLE, mine.bar_begin, b, 1, damage.data(), dxpl);
  f.write_row(f.max_strain, H5T_NATIVE_DOUBLE, mine.bar_begin, b, 1, mine.bar_cols[0].data(), dxpl);
  H5Pclose(dxpl);
  const double t2 = now();
  t.write = t2 - t1;
  check(H5Fflush(f.file, H5F_SCOPE_GLOBAL), "H5Fflush");  // MPI_File_sync under MPI-IO
  t.flush = now() - t2;
  MPI_Barrier(MPI_COMM_WORLD);
  t.total = now() - t0;
  return t;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Rank 0: both files hold the generated rows bit for bit.  Returns the bytes compared.
std::uint64_t compare_files(const std::filesystem::path& a, const std::filesystem::path& b,
                            const Options& o) {
  const hid_t fa = check_id(H5Fopen(a.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "H5Fopen");
  const hid_t fb = check_id(H5Fopen(b.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "H5Fopen");
  std::uint64_t bytes = 0;
  const auto rows = static_cast<hsize_t>(o.repeat);
  Part whole{0, o.nodes, 0, o.bars, {}, {}};
  std::vector<double> expect_disp, expect_vel, expect_damage, ra, rb;
  struct Set {
    const char* name;
    std::uint64_t row;  // elements in a row
  };
  const Set sets[] = {{"/snapshots/time", 1},
                      {"/snapshots/step", 1},
                      {"/snapshots/displacement", 3 * o.nodes},
                      {"/snapshots/velocity", 3 * o.nodes},
                      {"/snapshots/damage", o.bars},
                      {"/snapshots/max_strain", o.bars}};
  for (hsize_t k = 0; k < rows; ++k) {
    whole.fill(k);
    prepare_rows(whole.node_cols, whole.bar_cols[0], expect_disp, expect_vel, expect_damage);
    for (const Set& s : sets) {
      std::vector<double> expect;
      if (std::strcmp(s.name, "/snapshots/time") == 0) {
        expect = {static_cast<double>(k) * 1e-6};
      } else if (std::strcmp(s.name, "/snapshots/step") == 0) {
        const auto step = static_cast<std::int64_t>(k) * 100;
        expect.resize(1);
        std::memcpy(expect.data(), &step, sizeof step);
      } else if (std::strcmp(s.name, "/snapshots/displacement") == 0) {
        expect = expect_disp;
      } else if (std::strcmp(s.name, "/snapshots/velocity") == 0) {
        expect = expect_vel;
      } else if (std::strcmp(s.name, "/snapshots/damage") == 0) {
        expect = expect_damage;
      } else {
        expect = whole.bar_cols[0];
      }
      for (auto [file, buffer] : {std::pair{fa, &ra}, std::pair{fb, &rb}}) {
        const hid_t d = check_id(H5Dopen2(file, s.name, H5P_DEFAULT), "H5Dopen2");
        const hid_t type = check_id(H5Dget_type(d), "H5Dget_type");
        const hid_t space = check_id(H5Dget_space(d), "H5Dget_space");
        hsize_t dims[3] = {0, 0, 0};
        H5Sget_simple_extent_dims(space, dims, nullptr);
        if (dims[0] != rows) fail(fmt::format("{} has {} rows, not {}", s.name, dims[0], rows));
        hsize_t start[3] = {k, 0, 0}, count[3] = {1, dims[1], dims[2]};
        check(H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr), "select");
        const hsize_t elements = s.row;
        const hid_t mem = check_id(H5Screate_simple(1, &elements, nullptr), "memory space");
        buffer->assign(s.row, 0.0);
        const hid_t mem_type =
            H5Tequal(type, H5T_STD_I64LE) > 0 ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
        check(H5Dread(d, mem_type, mem, space, H5P_DEFAULT, buffer->data()), "H5Dread");
        H5Sclose(mem);
        H5Sclose(space);
        H5Tclose(type);
        H5Dclose(d);
      }
      const std::size_t nbytes = s.row * sizeof(double);
      if (std::memcmp(ra.data(), rb.data(), nbytes) != 0) {
        fail(fmt::format("{} row {} differs between the two files", s.name, k));
      }
      if (std::memcmp(ra.data(), expect.data(), nbytes) != 0) {
        fail(fmt::format("{} row {} differs from the generated values", s.name, k));
      }
      bytes += nbytes;
    }
  }
  H5Fclose(fa);
  H5Fclose(fb);
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  const Options o = parse(argc, argv);
  const std::vector<Part> parts = split(o, ranks);
  Part mine = parts[static_cast<std::size_t>(rank)];
  const std::uint64_t bytes_written =
      o.nodes * 6 * sizeof(double) + o.bars * 2 * sizeof(double) + 2 * sizeof(double);
  const std::uint64_t bytes_gathered = (o.nodes * kNodeColumns + o.bars * kBarColumns) * 8;
  const std::filesystem::path dir = o.dir / fmt::format("np{}", ranks);
  if (rank == 0) {
    std::filesystem::create_directories(dir);
    fmt::print(
        "snapshot_output_bench: {} ranks, {} nodes, {} bars, {} snapshots per method, {}\n"
        "  written per snapshot {:.1f} MB; gathered to rank 0 by (a) {:.1f} MB\n",
        ranks, o.nodes, o.bars, o.repeat, o.sync ? "(a) fsyncs after its flush" : "no fsync in (a)",
        static_cast<double>(bytes_written) / 1e6, static_cast<double>(bytes_gathered) / 1e6);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  const std::filesystem::path file_a = dir / "gather.h5", file_b = dir / "parallel.h5";

  std::vector<Timing> ta, tb;
  WholeState whole;
  if (rank == 0) {
    whole.node_cols.assign(kNodeColumns, std::vector<double>(o.nodes));
    whole.bar_cols.assign(kBarColumns, std::vector<double>(o.bars));
  }
  {
    std::unique_ptr<SnapshotFile> fa;
    if (rank == 0)
      fa = std::make_unique<SnapshotFile>(file_a, false, o.serial_fill_never, o.nodes, o.bars);
    SnapshotFile fb(file_b, true, true, o.nodes, o.bars);
    // The methods take turns, snapshot by snapshot, so both see the same machine load, and the
    // one going first alternates: (a) first at even snapshots, (b) first at odd ones.
    for (int k = 0; k < o.repeat; ++k) {
      const auto kk = static_cast<std::uint64_t>(k);
      mine.fill(kk);
      if (k % 2 == 1) tb.push_back(snapshot_parallel(fb, rank, mine, kk));
      ta.push_back(snapshot_gather(fa.get(), parts, rank, mine, whole, kk, o.sync));
      if (k % 2 == 0) tb.push_back(snapshot_parallel(fb, rank, mine, kk));
    }
  }
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) {
    const std::uint64_t compared = compare_files(file_a, file_b, o);
    std::filesystem::remove_all(dir);
    fmt::print(
        "  check: both files identical and equal to the generated data ({:.1f} MB compared)\n",
        static_cast<double>(compared) / 1e6);
    fmt::print("  {:<9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8}   (median of {}, seconds)\n",
               "method", "gather", "(MPI)", "prepare", "write", "flush", "total", "MB/s", o.repeat);
    for (auto [name, t] : {std::pair{"gather", &ta}, std::pair{"parallel", &tb}}) {
      auto med = [&](double Timing::*m) {
        std::vector<double> v;
        for (const Timing& x : *t) v.push_back(x.*m);
        return median(v);
      };
      const double total = med(&Timing::total);
      fmt::print("  {:<9} {:9.3f} {:9.3f} {:9.3f} {:9.3f} {:9.3f} {:9.3f} {:8.0f}\n", name,
                 med(&Timing::gather), med(&Timing::mpi), med(&Timing::prepare),
                 med(&Timing::write), med(&Timing::flush), total,
                 static_cast<double>(bytes_written) / 1e6 / total);
      std::string all;
      for (const Timing& x : *t) {
        all += fmt::format(" {:.3f}/{:.3f}", x.write, x.total);
      }
      fmt::print("  {:<9} write/total per snapshot:{}\n", "", all);
    }
  }
  MPI_Finalize();
  return 0;
}
