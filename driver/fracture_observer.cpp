#include "fracture_observer.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "../constitutive/nayfeh_hefzy.hpp"
#include "../constitutive/wave_speeds.hpp"
#include "../fracture/crack_tracker.hpp"
#include "../fracture/fracture_report.hpp"
#include "../fracture/surface_wave.hpp"
#include "../io/hdf5_file.hpp"
#include "../io/output_error.hpp"

namespace ldem {

FractureInputData fracture_input(const Model& model, const State& st, std::vector<double> damage) {
  const Network& net = model.network();
  const std::size_t nb = net.bars.size();
  FractureInputData d;
  d.broken.resize(nb);
  d.initially_broken.resize(nb);
  d.break_time = st.break_time;
  for (std::size_t b = 0; b < nb; ++b) {
    d.broken[b] = st.max_strain[b] >= net.bars.ultimate_strain[b] ? 1 : 0;
    d.initially_broken[b] = net.initial_max_strain[b] >= net.bars.ultimate_strain[b] ? 1 : 0;
    if (d.initially_broken[b]) d.break_time[b] = -1.0;  // broken from the start, not in the run
  }
  // The impactor (last node, no bonds) is no fragment of the specimen: it weighs nothing here.
  d.mass = net.nodes.mass;
  if (model.rotational.impactor && !d.mass.empty()) d.mass.back() = 0.0;
  d.damage = std::move(damage);
  fracture::FractureInput& in = d.input;
  in.x = net.nodes.x;
  in.y = net.nodes.y;
  in.z = net.nodes.z;
  in.mass = d.mass;
  in.node_a = net.bars.node_a;
  in.node_b = net.bars.node_b;
  in.fracture_area = net.bars.fracture_area;
  in.damage = d.damage;
  in.broken = d.broken;
  in.initially_broken = d.initially_broken;
  in.break_time = d.break_time;
  in.length_scale = net.spacing;
  // Plates are analysed in their plane; 3D blocks across their thinnest extent.
  int thin = 0;
  for (int k = 1; k < 3; ++k) {
    if (net.box_max[k] - net.box_min[k] < net.box_max[thin] - net.box_min[thin]) thin = k;
  }
  in.projection_normal = {thin == 0 ? 1.0 : 0.0, thin == 1 ? 1.0 : 0.0, thin == 2 ? 1.0 : 0.0};
  return d;
}

nlohmann::json observe_fracture(const Model& model, const State& st,
                                const std::vector<double>& damage,
                                const std::filesystem::path& dir) {
  const FractureInputData d = fracture_input(model, st, damage);
  return observe_fracture(model, d.input, st.time, dir);
}

nlohmann::json observe_fracture(const Model& model, const fracture::FractureInput& in,
                                double end_time, const std::filesystem::path& dir) {
  const Network& net = model.network();
  fracture::CrackAnalysisOptions options;
  for (const SymmetrySpec& sym : model.spec.lattice.symmetry) {
    fracture::MirrorPlane plane;
    plane.point = {0.0, 0.0, 0.0};
    plane.point[sym.axis] = sym.side == 0 ? net.box_min[sym.axis] : net.box_max[sym.axis];
    plane.normal = {0.0, 0.0, 0.0};
    plane.normal[sym.axis] = 1.0;
    options.mirror_planes.push_back(plane);
  }
  // The crack tracked is the connected crack: the broken bars joined to the notch through
  // broken bars (crack_analysis.hpp, connected_only); bars broken ahead of the tip join it only
  // when the bars between have broken too.
  options.connected_only = true;
  // Crack speed: least-squares slope of the tip's path length over a time window of
  // output.crack_speed_window (0.5 µs by default) holding at least 5 records, with its standard
  // error (crack_tracker.hpp).  Why a window: the tip advances in jumps of about Lc, so the
  // speed between two records Δt_rec apart is quantised in units of Lc/Δt_rec: with the 200
  // records below, 70 ns apart in the Zhang–Paulino case (14 µs), that unit is 0.71 km/s =
  // 0.74 c_R.  0.5 µs holds 7 such records and 5 Lc of growth at 0.5 c_R (Lc = 0.05 mm), and
  // the standard error of the slope is then about 0.02 c_R from the length resolution alone.
  fracture::CrackSpeedOptions speed;
  speed.window_time = model.spec.output.crack_speed_window;
  speed.min_window_samples = 5;
  fracture::CrackTracker tracker(options, speed);
  const double last = end_time;
  std::vector<double> times;
  const std::size_t samples = 200;
  for (std::size_t i = 1; i <= samples; ++i) {
    times.push_back(last * static_cast<double>(i) / static_cast<double>(samples));
  }
  tracker.replay(in, times);

  // The Rayleigh speed at the centre of the model (for graded materials a local value).  For the
  // cubic lattice, that of the lattice itself: its elastic constants C11 = (2 + 8δ/9)·φ·E,
  // C12 = C44 = (8δ/9)·φ·E (constitutive/nayfeh_hefzy.hpp; isotropic at ν = 0.25, cubic
  // otherwise), for a surface wave along a lattice axis (fracture/surface_wave.hpp), in plane
  // strain for a plate whose out-of-plane displacement is fixed and for a 3-D body, in plane stress
  // for a free plate one module thick.  For bonded particles, the isotropic value of the bond
  // material's E and ν (plane strain).
  const double cx = 0.5 * (net.box_min[0] + net.box_max[0]),
               cy = 0.5 * (net.box_min[1] + net.box_max[1]),
               cz = 0.5 * (net.box_min[2] + net.box_max[2]);
  const MaterialField young(model.spec.material.young_modulus, net.box_min, net.box_max);
  const MaterialField density(model.spec.material.density, net.box_min, net.box_max);
  const double e_c = young.at(cx, cy, cz), rho_c = density.at(cx, cy, cz),
               nu = model.spec.material.poisson_ratio;
  double c_r = 0.0;
  std::string c_r_note;
  if (model.particles) {
    c_r = rayleigh_wave_speed(e_c, nu, rho_c);
    c_r_note =
        "isotropic Rayleigh speed of the bond material's E and Poisson ratio (plane strain) "
        "at the model's centre";
  } else {
    const NayfehHefzy nh = NayfehHefzy::from_poisson(nu);
    const bool plate = std::min({model.spec.lattice.modules[0], model.spec.lattice.modules[1],
                                 model.spec.lattice.modules[2]}) == 1;
    const bool plane_strain = model.spec.lattice.plane_strain || !plate;
    c_r = fracture::orthotropic_rayleigh_speed(
        fracture::cubic_in_plane(nh.c11_factor() * e_c, nh.c12_factor() * e_c,
                                 nh.c44_factor() * e_c, plane_strain),
        rho_c);
    c_r_note = std::string(
                   "Rayleigh speed of the lattice (its C11, C12, C44 from E and the "
                   "lattice Poisson ratio; wave along a lattice axis), ") +
               (plane_strain ? "plane strain" : "plane stress (free plate one module thick)") +
               ", at the model's centre";
  }

  const fracture::FractureReport report =
      fracture::make_fracture_report(in, end_time, options, &tracker, c_r);
  nlohmann::json j = fracture::to_json(report);
  j["rayleigh_speed_note"] = c_r_note;

  if (dir.empty()) return j;
  // fracture.csv: the crack history.
  const auto& hist = report.history;
  // A file that cannot be written is an output error (exit code 6), not a silently missing or
  // truncated history.
  const std::filesystem::path csv = dir / "fracture.csv";
  errno = 0;
  std::FILE* f = std::fopen(csv.c_str(), "w");
  if (f == nullptr) {
    throw OutputError(csv.string() + ": cannot write: " + std::strerror(errno));
  }
  {
    std::fprintf(f,
                 "time,crack_length,crack_speed,crack_speed_uncertainty,coalescence,tip_x,tip_y,"
                 "tip_z,fractured_area,broken_bars\n");
    for (std::size_t i = 0; i < hist.size(); ++i) {
      const double v = i < report.crack_speed.size() ? report.crack_speed[i] : 0.0;
      const double u =
          i < report.crack_speed_uncertainty.size() ? report.crack_speed_uncertainty[i] : 0.0;
      std::fprintf(f, "%.17g,%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g,%.17g,%zu\n", hist[i].time,
                   hist[i].crack_length, v, u, hist[i].coalescence ? 1 : 0, hist[i].tip_x,
                   hist[i].tip_y, hist[i].tip_z, hist[i].fractured_area, hist[i].broken_bars);
    }
    const bool failed = std::ferror(f) != 0;
    const int err = errno;
    if (std::fclose(f) != 0 || failed) {
      throw OutputError(csv.string() + ": cannot write: " + std::strerror(failed ? err : errno));
    }
  }
  // results.h5 /fracture: the same history, plus per-bar fragment labels are left to the
  // summary (fragment masses).
  h5::File file = h5::File::open(dir / "results.h5", h5::File::Mode::read_write);
  if (file.exists("/fracture")) file.remove("/fracture");
  file.create_group("/fracture");
  std::vector<double> col(hist.size());
  auto put = [&](const char* name, auto get) {
    for (std::size_t i = 0; i < hist.size(); ++i) col[i] = get(i);
    file.write(std::string("/fracture/") + name, col);
  };
  put("time", [&](std::size_t i) { return hist[i].time; });
  put("crack_length", [&](std::size_t i) { return hist[i].crack_length; });
  put("crack_speed",
      [&](std::size_t i) { return i < report.crack_speed.size() ? report.crack_speed[i] : 0.0; });
  put("crack_speed_uncertainty", [&](std::size_t i) {
    return i < report.crack_speed_uncertainty.size() ? report.crack_speed_uncertainty[i] : 0.0;
  });
  put("tip_x", [&](std::size_t i) { return hist[i].tip_x; });
  put("tip_y", [&](std::size_t i) { return hist[i].tip_y; });
  put("fractured_area", [&](std::size_t i) { return hist[i].fractured_area; });
  file.close();
  return j;
}

}  // namespace ldem
