#include "xmrsim/io/hdf5_dataset.h"

#include <H5Cpp.h>
#include <hdf5_hl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "xmrsim/common/errors.h"
#include "xmrsim/common/version.h"
#include "xmrsim/compensator/angle.h"
#include "xmrsim/io/files.h"
#include "xmrsim/io/scenario_yaml.h"

namespace xmr::io {
using sim::SegmentData;
using sim::Simulation;
namespace {

// Variable-length UTF-8 strings: h5py returns str, MATLAB and netCDF tools read them as text.
void StringAttr(H5::H5Object& obj, const char* name, const std::string& value) {
  H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
  t.setCset(H5T_CSET_UTF8);
  H5::Attribute a = obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
  a.write(t, value);
}

void Uint64Attr(H5::H5Object& obj, const char* name, uint64_t value) {
  H5::Attribute a = obj.createAttribute(name, H5::PredType::STD_U64LE, H5::DataSpace(H5S_SCALAR));
  a.write(H5::PredType::NATIVE_UINT64, &value);
}

// One extendible, chunked dataset of `cols` columns (1 = a vector).
struct Column {
  H5::DataSet ds;
  hsize_t cols = 1, rows = 0;
  int rank = 1;
  void Append(const double* data, hsize_t n) {
    if (n == 0) return;
    const hsize_t dims[2] = {rows + n, cols};
    ds.extend(dims);
    H5::DataSpace file = ds.getSpace();
    const hsize_t start[2] = {rows, 0}, count[2] = {n, cols};
    file.selectHyperslab(H5S_SELECT_SET, count, start);
    H5::DataSpace mem(rank, count);
    ds.write(data, H5::PredType::NATIVE_DOUBLE, mem, file);
    rows += n;
  }
};

Column MakeColumn(H5::Group& g, const char* name, hsize_t cols, const char* units,
                  const char* description, bool matrix = false) {
  const int rank = cols == 1 && !matrix ? 1 : 2;
  const hsize_t dims[2] = {0, cols}, maxdims[2] = {H5S_UNLIMITED, cols};
  H5::DataSpace space(rank, dims, maxdims);
  H5::DSetCreatPropList dcpl;
  H5Pset_obj_track_times(dcpl.getId(), false);
  const hsize_t chunk[2] = {kHdf5ChunkRows, cols};
  dcpl.setChunk(rank, chunk);
  dcpl.setShuffle();  // byte planes of the doubles, then deflate: deterministic, so the same
  dcpl.setDeflate(kHdf5Deflate);  // scenario and seed still give the same bytes
  Column c{g.createDataSet(name, H5::PredType::IEEE_F64LE, space, dcpl), cols, 0, rank};
  StringAttr(c.ds, "units", units);
  StringAttr(c.ds, "description", description);
  return c;
}

// A coordinate variable for a second axis (xarray, netCDF tools): a small dataset of labels made
// a dimension scale of that name and attached to dimension 1 of each dataset in `to`.
void LabelAxis(H5::Group& g, const char* name, const std::vector<std::string>& labels,
               const char* description, std::initializer_list<const H5::DataSet*> to) {
  const hsize_t n = labels.size();
  H5::DataSpace space(1, &n);
  H5::DSetCreatPropList dcpl;
  H5Pset_obj_track_times(dcpl.getId(), false);
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  type.setCset(H5T_CSET_UTF8);
  H5::DataSet ds = g.createDataSet(name, type, space, dcpl);
  std::vector<const char*> text;
  for (const auto& l : labels) text.push_back(l.c_str());
  ds.write(text.data(), type);
  StringAttr(ds, "description", description);
  if (H5DSset_scale(ds.getId(), name) < 0)
    throw H5::DataSetIException("H5DSset_scale",
                                std::string("cannot make '") + name + "' a dimension scale");
  for (const H5::DataSet* d : to)
    if (H5DSattach_scale(d->getId(), ds.getId(), 1) < 0)
      throw H5::DataSetIException("H5DSattach_scale", std::string("cannot attach '") + name + "'");
}

struct SegmentColumns {
  H5::Group group;
  Column time, position, x, y, y_comp, field, magnetization, amplitude, saturation, signals,
      field_channel, distance;
  Column y_comp_scheduled;  // a scheduled run's: made with the first segment that has it
  bool with_y_comp = false;
};

hid_t CreateGroup(H5::H5File& f, const char* name) {
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  const hid_t gid = H5Gcreate2(f.getId(), name, H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (gid < 0) throw H5::GroupIException("H5Gcreate2", std::string("cannot create group ") + name);
  return gid;
}

void OpenSegment(H5::H5File& f, const char* name, const char* what,
                 const std::vector<std::string>& films, bool with_y_comp, bool scale_source,
                 SegmentColumns* s) {
  const hid_t gid = CreateGroup(f, name);
  s->group = H5::Group(gid);  // takes its own reference; ours is released below
  H5Gclose(gid);
  H5::Group& g = s->group;
  StringAttr(g, "description", what);
  s->time = MakeColumn(g, "time", 1, "s", "time of each sample");
  // `time` is the dimension scale of every per-sample dataset (xarray, netCDF tools).
  if (H5DSset_scale(s->time.ds.getId(), "time") < 0)
    throw H5::DataSetIException("H5DSset_scale", "cannot make 'time' a dimension scale");
  if (scale_source)
    s->position = MakeColumn(g, "position", 1, "m", "head position along the scale");
  else
    s->position = MakeColumn(g, "position", 1, "rad",
                             "field angle of the uniform source (rotating field: its direction; "
                             "linear and step: the drive phase)");
  s->x = MakeColumn(g, "x", 1, "deg", "reference electrical angle, [0, 360)");
  s->y = MakeColumn(g, "y", 1, "deg", "decoded sensor output, electrical angle, [0, 360)");
  s->with_y_comp = with_y_comp;
  if (with_y_comp)
    s->y_comp = MakeColumn(g, "y_comp", 1, "deg", "compensated output, electrical angle, [0, 360)");
  s->field = MakeColumn(g, "field", 3, "A/m",
                        "applied field at the chip centre (x along, y across, z up)");
  s->magnetization = MakeColumn(g, "magnetization_angle", films.size(), "deg",
                                "mean magnetization angle of each film (column), film frame", true);
  std::string list;
  for (const auto& d : films) list += (list.empty() ? "" : "; ") + d;
  StringAttr(s->magnetization.ds, "films", list);
  s->amplitude = MakeColumn(g, "amplitude_ratio", 1, "1",
                            "vector length of the readings over a saturated film's amplitude");
  s->saturation =
      MakeColumn(g, "film_saturation", 1, "1", "smallest |<m>| over the films (1 = saturated)");
  s->signals =
      MakeColumn(g, "signals", 2, "V", "ADC readings of bridge channels A (cos) and B (sin)");
  s->field_channel = MakeColumn(g, "field_channel", 1, "T",
                                "field-magnitude channel of the read head: |B| at the chip centre "
                                "with its noise (electronics.field_channel_noise_mT)");
  s->distance = MakeColumn(g, "distance", 1, "m",
                           "true sensing distance of the chip centre, runout included (0 for "
                           "uniform fields)");
  for (Column* c : {&s->position, &s->x, &s->y, &s->y_comp, &s->field, &s->magnetization,
                    &s->amplitude, &s->saturation, &s->signals, &s->field_channel, &s->distance})
    if (c->ds.getId() > 0 && H5Iis_valid(c->ds.getId()) > 0 &&
        H5DSattach_scale(c->ds.getId(), s->time.ds.getId(), 0) < 0)
      throw H5::DataSetIException("H5DSattach_scale", "cannot attach the time scale");
  // The second axes, labelled, so that every dataset's dimensions are named.
  LabelAxis(g, "component", {"x", "y", "z"},
            "field component (film frame: x along, y across, z up)", {&s->field.ds});
  LabelAxis(g, "channel", {"A", "B"}, "bridge channel (A: cos, B: sin)", {&s->signals.ds});
  std::vector<std::string> film_labels;
  for (size_t i = 0; i < films.size(); ++i) film_labels.push_back("film " + std::to_string(i));
  LabelAxis(g, "film", film_labels,
            "the film of each column (attribute films of "
            "magnetization_angle describes them)",
            {&s->magnetization.ds});
}

std::vector<double> ReadVector(H5::Group& g, const std::string& name, const std::string& path) {
  if (!g.nameExists(name)) throw std::invalid_argument(path + ": missing dataset '" + name + "'");
  if (g.childObjType(name) != H5O_TYPE_DATASET)
    throw std::invalid_argument(path + ": '" + name + "' is not a dataset");
  H5::DataSet ds = g.openDataSet(name);
  // Numbers of an ordinary width only: a file may declare a float of 2^35 bits, and HDF5 then
  // allocates its conversion buffers by that width (4 GB for a 7 kB file).
  const H5T_class_t type = ds.getTypeClass();
  const size_t width = H5::DataType(H5Dget_type(ds.getId())).getSize();
  if ((type != H5T_FLOAT && type != H5T_INTEGER) ||
      !(width == 1 || width == 2 || width == 4 || width == 8) || (type == H5T_FLOAT && width < 4))
    throw std::invalid_argument(path + ": dataset '" + name +
                                "' does not hold numbers (expected 32- or 64-bit floats or "
                                "integers)");
  // Chunks are read whole: a declared chunk is bounded like the data (kMaxHdf5ChunkBytes).
  {
    H5::DSetCreatPropList dcpl = ds.getCreatePlist();
    if (dcpl.getLayout() == H5D_CHUNKED) {
      hsize_t chunk[H5S_MAX_RANK] = {};
      const int rank = dcpl.getChunk(H5S_MAX_RANK, chunk);
      double bytes = static_cast<double>(width);
      for (int i = 0; i < rank; ++i) bytes *= static_cast<double>(chunk[i]);
      if (!(bytes <= kMaxHdf5ChunkBytes))
        throw std::invalid_argument(path + ": dataset '" + name + "' declares chunks of " +
                                    std::to_string(static_cast<unsigned long long>(bytes)) +
                                    " bytes; the limit is 64 MiB");
    }
  }
  H5::DataSpace sp = ds.getSpace();
  if (sp.getSimpleExtentNdims() != 1)
    throw std::invalid_argument(path + ": dataset '" + name + "' is not 1-D");
  hsize_t n = 0;
  sp.getSimpleExtentDims(&n);
  // Bounded work: a small file may declare a huge dataset. Refuse beyond the documented limit,
  // and a dataset that stores less than a byte per declared sample (no real log compresses so).
  if (n > kMaxHdf5LogSamples)
    throw std::invalid_argument(path + ": dataset '" + name + "' declares " + std::to_string(n) +
                                " samples; the limit is " + std::to_string(kMaxHdf5LogSamples));
  // deflate reaches about 1000:1 at best (zlib), so a dataset that stores less than n / 1024
  // bytes is not complete, and a small file cannot make us allocate much more than 1000x itself.
  const hsize_t stored = H5Dget_storage_size(ds.getId());
  if (n > 0 && stored < n / 1024 + 1)
    throw std::invalid_argument(path + ": dataset '" + name + "' declares " + std::to_string(n) +
                                " samples but stores " + std::to_string(stored) +
                                " bytes; expected a complete dataset");
  std::vector<double> v(n);
  if (n) ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
  return v;
}

}  // namespace

std::string Hdf5Log::UnitOf(const std::string& name) const {
  for (const auto& [k, v] : units)
    if (k == name) return v;
  return "";
}

bool IsHdf5Path(const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  return ext == ".h5" || ext == ".hdf5";
}

namespace {

std::atomic<bool> g_hdf5_write_failed{false};

// Bytes one sample takes in the file: time, position, x, y (and y_comp), field (3), signals (2),
// amplitude_ratio, film_saturation and one magnetization angle per film.
double BytesPerSample(size_t films, bool y_comp) {
  return 8.0 * (4 + (y_comp ? 1 : 0) + 3 + 2 + 2 + 2 + static_cast<double>(films));
}

// Room for the last, partly filled chunk of every dataset of both segments (HDF5 allocates
// whole chunks) and for the metadata HDF5 writes at close.
double FixedBytes(size_t films) {
  return 2.0 * BytesPerSample(films, true) * kHdf5ChunkRows + (1 << 20);
}

// A full disk (or a file-size limit) is found before HDF5 writes into it: HDF5 cannot recover
// from a failed write (its objects stay half-closed, print their own errors and crash the
// library's clean-up at exit). Throws IoError naming the file, what is needed and what is free.
void CheckRoomFor(const std::string& path, const std::string& display, double need) {
  double room = HUGE_VAL;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  struct statvfs fs {};
  if (statvfs(dir.empty() ? "." : dir.c_str(), &fs) == 0)
    room = static_cast<double>(fs.f_bavail) * static_cast<double>(fs.f_frsize);
  struct stat st {};
  const double used = stat(path.c_str(), &st) == 0 ? static_cast<double>(st.st_size) : 0.0;
  struct rlimit rl {};
  if (getrlimit(RLIMIT_FSIZE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
    room = std::min(room, static_cast<double>(rl.rlim_cur) - used);
  if (!(need <= room)) {
    std::ostringstream m;
    m.precision(3);
    m << "not enough room to write: about " << need / 1e6 << " MB more needed, "
      << std::max(0.0, room) / 1e6
      << " MB free (disk full or a file-size limit); nothing written, an existing file is kept";
    throw IoError(display, m.str());
  }
}

}  // namespace

bool Hdf5WriteFailed() { return g_hdf5_write_failed.load(); }

struct Hdf5DatasetWriter::Impl {
  std::string path, display;
  size_t films = 1;
  bool with_y_comp = false;
  double remaining_samples = 0;  // still to come, at most (the scenario's estimate)
  H5::H5File file;
  SegmentColumns seg[2];
  bool closed = false;

  // A full disk (or a file-size limit) is found before HDF5 writes into it: HDF5 cannot
  // recover from a failed write (its objects stay half-closed and crash the library's clean-up
  // at exit). Throws IoError naming the file, what is needed and what is free.
  void CheckRoom() const {
    CheckRoomFor(path, display,
                 remaining_samples * BytesPerSample(films, with_y_comp) + FixedBytes(films));
  }
  void Wrote(size_t n) { remaining_samples = std::max(0.0, remaining_samples - n); }
};

Hdf5DatasetWriter::Hdf5DatasetWriter(const std::string& path, const std::string& display,
                                     const sim::Scenario& scenario,
                                     const std::vector<std::string>& films, bool with_y_comp,
                                     double expected_samples)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->display = display;
  impl_->films = films.size();
  impl_->with_y_comp = with_y_comp;
  impl_->remaining_samples =
      expected_samples >= 0 ? expected_samples : sim::EstimateSamples(scenario);
  impl_->CheckRoom();  // before the file exists
  try {
    H5::Exception::dontPrint();
    H5::FileCreatPropList fcpl;
    H5Pset_obj_track_times(fcpl.getId(), false);  // the root group's times, too
    H5::FileAccPropList fapl;
    H5Pset_libver_bounds(fapl.getId(), H5F_LIBVER_V18, H5F_LIBVER_V18);
    impl_->file = H5::H5File(path, H5F_ACC_TRUNC, fcpl, fapl);
    H5::Group root = impl_->file.openGroup("/");
    const bool scale_source = scenario.field_source == sim::FieldSourceKind::kScale;
    StringAttr(root, "scenario", ScenarioToYaml(scenario));
    Uint64Attr(root, "seed", scenario.seed);
    StringAttr(root, "version", kVersion);
    StringAttr(root, "description",
               "xmrsim virtual encoder dataset: calibration sweep and validation run");
    OpenSegment(impl_->file, "calibration", "the paper's calibration sweep: one way, turn, back",
                films, with_y_comp, scale_source, &impl_->seg[0]);
    OpenSegment(impl_->file, "validation",
                "validation run over the range with changes of direction", films, with_y_comp,
                scale_source, &impl_->seg[1]);
    impl_->films = films.size();
  } catch (const H5::Exception& e) {
    g_hdf5_write_failed = true;
    throw IoError(display, "HDF5 write failed: " + e.getDetailMsg());
  }
}

Hdf5DatasetWriter::~Hdf5DatasetWriter() = default;

void Hdf5DatasetWriter::Append(sim::Segment segment, const sim::EncoderSample* p, size_t n) {
  SegmentColumns& s = impl_->seg[segment == sim::Segment::kCalibration ? 0 : 1];
  if (s.with_y_comp)
    throw std::logic_error("HDF5 writer: a compensated dataset is written by AppendSegment");
  const size_t nf = impl_->films;
  std::vector<double> t(n), pos(n), x(n), y(n), m(n * nf), amp(n), sat(n), field(3 * n), sig(2 * n),
      fc(n), dist(n);
  for (size_t k = 0; k < n; ++k) {
    t[k] = p[k].time_s;
    pos[k] = p[k].position;
    x[k] = compensator::WrapPositive(p[k].x_el_deg, 360.0);
    y[k] = p[k].y_deg;
    for (size_t f = 0; f < nf; ++f) m[k * nf + f] = p[k].magnetization_deg[f];
    amp[k] = p[k].amplitude_ratio;
    sat[k] = p[k].film_saturation;
    for (int i = 0; i < 3; ++i) field[3 * k + i] = p[k].field(i);
    for (int i = 0; i < 2; ++i) sig[2 * k + i] = p[k].signals_V(i);
    fc[k] = p[k].field_channel_T;
    dist[k] = p[k].distance_m;
  }
  impl_->CheckRoom();
  impl_->Wrote(n);
  try {
    s.time.Append(t.data(), n);
    s.position.Append(pos.data(), n);
    s.x.Append(x.data(), n);
    s.y.Append(y.data(), n);
    s.field.Append(field.data(), n);
    s.magnetization.Append(m.data(), n);
    s.amplitude.Append(amp.data(), n);
    s.saturation.Append(sat.data(), n);
    s.signals.Append(sig.data(), n);
    s.field_channel.Append(fc.data(), n);
    s.distance.Append(dist.data(), n);
  } catch (const H5::Exception& e) {
    g_hdf5_write_failed = true;
    throw IoError(impl_->display, "HDF5 write failed: " + e.getDetailMsg());
  }
}

void Hdf5DatasetWriter::AppendSegment(sim::Segment segment, const SegmentData& d) {
  SegmentColumns& s = impl_->seg[segment == sim::Segment::kCalibration ? 0 : 1];
  const size_t n = d.x_deg.size();
  std::vector<double> field, sig;
  for (const auto& v : d.field) field.insert(field.end(), {v.x(), v.y(), v.z()});
  for (const auto& v : d.signals_V) sig.insert(sig.end(), {v.x(), v.y()});
  impl_->CheckRoom();
  impl_->Wrote(n);
  try {
    s.time.Append(d.time_s.data(), n);
    s.position.Append(d.position_m.data(), n);
    s.x.Append(d.x_deg.data(), n);
    s.y.Append(d.y_deg.data(), n);
    if (s.with_y_comp) {
      if (d.y_comp_deg.size() != n)
        throw std::logic_error("HDF5 writer: y_comp has another length than x");
      s.y_comp.Append(d.y_comp_deg.data(), n);
    }
    if (!d.y_comp_scheduled_deg.empty()) {
      if (d.y_comp_scheduled_deg.size() != n)
        throw std::logic_error("HDF5 writer: y_comp_scheduled has another length than x");
      if (s.y_comp_scheduled.ds.getId() <= 0) {
        s.y_comp_scheduled = MakeColumn(
            s.group, "y_comp_scheduled", 1, "deg",
            "output compensated by the distance schedule (compensator.schedule), electrical "
            "angle, [0, 360)");
        if (H5DSattach_scale(s.y_comp_scheduled.ds.getId(), s.time.ds.getId(), 0) < 0)
          throw H5::DataSetIException("H5DSattach_scale", "cannot attach the time scale");
      }
      s.y_comp_scheduled.Append(d.y_comp_scheduled_deg.data(), n);
    }
    s.field.Append(field.data(), n);
    if (d.magnetization_deg.size() != n * impl_->films || d.amplitude_ratio.size() != n ||
        d.film_saturation.size() != n)
      throw std::logic_error("HDF5 writer: a segment's channels differ in length");
    s.magnetization.Append(d.magnetization_deg.data(), n);
    s.amplitude.Append(d.amplitude_ratio.data(), n);
    s.saturation.Append(d.film_saturation.data(), n);
    s.signals.Append(sig.data(), n);
    if (d.field_channel_T.size() != n || d.distance_m.size() != n)
      throw std::logic_error("HDF5 writer: a segment's channels differ in length");
    s.field_channel.Append(d.field_channel_T.data(), n);
    s.distance.Append(d.distance_m.data(), n);
  } catch (const H5::Exception& e) {
    g_hdf5_write_failed = true;
    throw IoError(impl_->display, "HDF5 write failed: " + e.getDetailMsg());
  }
}

void Hdf5DatasetWriter::Close() {
  if (impl_->closed) return;
  try {
    for (auto& s : impl_->seg) s = SegmentColumns{};
    impl_->file.flush(H5F_SCOPE_GLOBAL);
    impl_->file.close();
    impl_->closed = true;
  } catch (const H5::Exception& e) {
    g_hdf5_write_failed = true;
    throw IoError(impl_->display, "HDF5 write failed: " + e.getDetailMsg());
  }
}

void WriteSimulationHdf5(const std::string& path, const Simulation& sim, bool overwrite) {
  WriteAtomicallyToPath(path, overwrite, [&](const std::string& tmp) {
    const bool y_comp = !sim.calibration.y_comp_deg.empty() || !sim.validation.y_comp_deg.empty();
    const bool scheduled = !sim.validation.y_comp_scheduled_deg.empty();
    // The room check counts samples of BytesPerSample; the schedule's column is 8 bytes more.
    const double per = BytesPerSample(sim.films.size(), y_comp);
    Hdf5DatasetWriter w(
        tmp, path, sim.scenario, sim.films, y_comp,
        static_cast<double>(sim.calibration.x_deg.size() + sim.validation.x_deg.size()) *
            (scheduled ? (per + 8.0) / per : 1.0));
    w.AppendSegment(sim::Segment::kCalibration, sim.calibration);
    w.AppendSegment(sim::Segment::kValidation, sim.validation);
    w.Close();
  });
}

void SimulateToHdf5(const std::string& path, const sim::Scenario& scenario, bool overwrite,
                    const sim::SimulateOptions& options) {
  WriteAtomicallyToPath(path, overwrite, [&](const std::string& tmp) {
    const double samples = static_cast<double>(
        sim::MotionOf(scenario, options.max_samples).x_el_deg.size());  // exact, for the room
    Hdf5DatasetWriter w(tmp, path, scenario, sim::FilmDescriptions(scenario), false, samples);
    sim::Simulate(scenario, w, options);
    w.Close();
  });
}

namespace {

// One segment of an open file; `path` names it in messages.
// A dataset's `units` attribute when it is a short text (at most kMaxUnitLength bytes of
// printable ASCII), else "": a unit is a label, never a reason to refuse a log.
constexpr size_t kMaxUnitLength = 32;
std::string ShortUnits(H5::Group& g, const char* name) {
  try {
    H5::DataSet ds = g.openDataSet(name);
    if (!ds.attrExists("units")) return "";
    H5::Attribute a = ds.openAttribute("units");
    if (a.getTypeClass() != H5T_STRING || a.getSpace().getSimpleExtentNpoints() != 1) return "";
    H5::StrType t = a.getStrType();
    std::string u;
    if (t.isVariableStr()) {  // as xmrsim and h5py write text
      a.read(t, u);
    } else {
      if (t.getSize() > kMaxUnitLength) return "";
      u.assign(t.getSize(), '\0');
      a.read(t, u.data());
      u.resize(std::strlen(u.c_str()));
    }
    if (u.size() > kMaxUnitLength) return "";
    for (char c : u)
      if (c < 0x20 || c > 0x7e) return "";
    return u;
  } catch (const H5::Exception&) {
    return "";
  }
}

Hdf5Log ReadSegment(H5::H5File& f, const std::string& path, const std::string& segment) {
  if (!f.nameExists(segment))
    throw std::invalid_argument(path + ": missing group '/" + segment + "'");
  if (f.childObjType(segment) != H5O_TYPE_GROUP)
    throw std::invalid_argument(path + ": '/" + segment + "' is not a group");
  H5::Group g = f.openGroup(segment);
  Hdf5Log log;
  log.x = ReadVector(g, "x", path);
  log.y = ReadVector(g, "y", path);
  if (g.nameExists("y_comp")) log.y_comp = ReadVector(g, "y_comp", path);
  if (g.nameExists("time")) log.time = ReadVector(g, "time", path);
  if (g.nameExists("position")) log.position = ReadVector(g, "position", path);
  if (g.nameExists("field_channel")) log.field_channel = ReadVector(g, "field_channel", path);
  if (g.nameExists("distance")) log.distance = ReadVector(g, "distance", path);
  // Every dataset read must have x's length: a shorter one would be read past its end.
  const size_t n = log.x.size();
  auto same_length = [&](const std::vector<double>& v, const char* name) {
    if (!v.empty() && v.size() != n)
      throw std::invalid_argument(path + ": dataset '/" + segment + "/" + name + "' has " +
                                  std::to_string(v.size()) + " samples; expected " +
                                  std::to_string(n) + " (the length of 'x')");
  };
  if (log.y.size() != n)
    throw std::invalid_argument(path + ": dataset '/" + segment + "/y' has " +
                                std::to_string(log.y.size()) + " samples; expected " +
                                std::to_string(n) + " (the length of 'x')");
  same_length(log.y_comp, "y_comp");
  same_length(log.time, "time");
  same_length(log.position, "position");
  same_length(log.field_channel, "field_channel");
  same_length(log.distance, "distance");
  for (const char* name : {"x", "y", "y_comp", "time", "position", "field_channel", "distance"})
    if (g.nameExists(name))
      if (std::string u = ShortUnits(g, name); !u.empty()) log.units.emplace_back(name, u);
  return log;
}

}  // namespace

namespace {
// What a column of a user's log holds, for its HDF5 description.
std::string LogColumnDescription(const std::string& name) {
  if (name == "time" || name == "time_s") return "time of each sample";
  if (name == "x") return "reference position (the log's x column)";
  if (name == "y") return "sensor output (the log's y column)";
  if (name == "y_comp") return "compensated output";
  if (name == "e_hat") return "correction applied, y - y_comp within the period";
  return "column '" + name + "' of the log";
}
}  // namespace

void WriteLogHdf5(const std::string& path, bool overwrite, const std::string& segment,
                  const std::vector<std::pair<std::string, std::vector<double>>>& columns,
                  const std::vector<std::pair<std::string, std::string>>& units,
                  const std::string& description) {
  WriteAtomicallyToPath(path, overwrite, [&](const std::string& tmp) {
    // The room it needs, before HDF5 writes: the columns, a last chunk each, the metadata.
    double need = 1 << 20;
    for (const auto& [name, data] : columns)
      need += 8.0 * (static_cast<double>(data.size()) + kHdf5ChunkRows);
    CheckRoomFor(tmp, path, need);
    try {
      H5::Exception::dontPrint();
      H5::FileCreatPropList fcpl;
      H5Pset_obj_track_times(fcpl.getId(), false);
      H5::FileAccPropList fapl;
      H5Pset_libver_bounds(fapl.getId(), H5F_LIBVER_V18, H5F_LIBVER_V18);
      H5::H5File file(tmp, H5F_ACC_TRUNC, fcpl, fapl);
      H5::Group root = file.openGroup("/");
      StringAttr(root, "version", kVersion);
      StringAttr(root, "description", description);
      const hid_t gid = CreateGroup(file, segment.c_str());
      H5::Group g(gid);
      H5Gclose(gid);
      std::vector<Column> made;
      int time_index = -1;
      for (const auto& [name, data] : columns) {
        std::string u;
        for (const auto& [k, v] : units)
          if (k == name && u.empty()) u = v;  // the first match
        made.push_back(
            MakeColumn(g, name.c_str(), 1, u.c_str(), LogColumnDescription(name).c_str()));
        made.back().Append(data.data(), data.size());
        if (name == "time") time_index = static_cast<int>(made.size()) - 1;
      }
      const char* scale_name = "time";
      if (time_index < 0 && !columns.empty()) {
        // No time column: the sample number is the first dimension's scale, so that every
        // dataset's dimension is named (xarray, netCDF tools).
        std::vector<double> k(columns.front().second.size());
        for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<double>(i);
        made.push_back(
            MakeColumn(g, "sample", 1, "1", "sample number, from 0 (the log has no time column)"));
        made.back().Append(k.data(), k.size());
        time_index = static_cast<int>(made.size()) - 1;
        scale_name = "sample";
      }
      if (time_index >= 0) {
        if (H5DSset_scale(made[time_index].ds.getId(), scale_name) < 0)
          throw H5::DataSetIException("H5DSset_scale", "cannot make 'time' a dimension scale");
        for (int i = 0; i < static_cast<int>(made.size()); ++i)
          if (i != time_index &&
              H5DSattach_scale(made[i].ds.getId(), made[time_index].ds.getId(), 0) < 0)
            throw H5::DataSetIException("H5DSattach_scale", "cannot attach the time scale");
      }
      made.clear();
      file.flush(H5F_SCOPE_GLOBAL);
      file.close();
    } catch (const H5::Exception& e) {
      g_hdf5_write_failed = true;
      throw IoError(path, "HDF5 write failed: " + e.getDetailMsg());
    }
  });
}

void WriteCompensatedCopyHdf5(const std::string& path, bool overwrite, const std::string& input,
                              const std::string& segment, const std::vector<double>& y_comp,
                              const std::vector<double>& e_hat, const std::string& unit,
                              const std::string& description) {
  WriteAtomicallyToPath(path, overwrite, [&](const std::string& tmp) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(input, ec);
    if (ec) throw IoError(input, "cannot read: " + ec.message());
    CheckRoomFor(tmp, path,
                 static_cast<double>(size) + 16.0 * (y_comp.size() + kHdf5ChunkRows) + (1 << 20));
    // The bytes as they are (the reader has parsed this file in its child already), then only
    // the segment's two columns and one root attribute change.
    {  // into the temporary file as it is, so that it keeps the mode the output is to have
      std::ifstream in(input, std::ios::binary);
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!in) throw IoError(input, "cannot open for reading");
      if (!out) throw IoError(path, "cannot open the temporary file for writing");
      out << in.rdbuf();
      out.flush();
      if (!out) throw IoError(path, "write failed while copying " + input + " (disk full?)");
    }
    try {
      H5::Exception::dontPrint();
      H5::H5File file(tmp, H5F_ACC_RDWR);
      H5::Group g = file.openGroup(segment);
      const bool has_time = g.nameExists("time");
      H5::DataSet time;
      if (has_time) time = g.openDataSet("time");
      for (const char* name : {"y_comp", "e_hat"}) {
        if (!g.nameExists(name)) continue;
        H5::DataSet old = g.openDataSet(name);
        // Off the time scale's list of references first, so that it names no removed dataset.
        if (has_time && H5DSis_attached(old.getId(), time.getId(), 0) > 0 &&
            H5DSdetach_scale(old.getId(), time.getId(), 0) < 0)
          throw H5::DataSetIException("H5DSdetach_scale", std::string("cannot detach ") + name);
        old.close();
        g.unlink(name);
      }
      const std::string what = unit == "deg" ? "electrical angle [deg]" : "[" + unit + "]";
      std::vector<Column> made;
      made.push_back(
          MakeColumn(g, "y_comp", 1, unit.c_str(), ("compensated output, " + what).c_str()));
      made.back().Append(y_comp.data(), y_comp.size());
      made.push_back(
          MakeColumn(g, "e_hat", 1, unit.c_str(),
                     ("correction applied, y - y_comp within the period, " + what).c_str()));
      made.back().Append(e_hat.data(), e_hat.size());
      if (has_time)
        for (const Column& c : made)
          if (H5DSattach_scale(c.ds.getId(), time.getId(), 0) < 0)
            throw H5::DataSetIException("H5DSattach_scale", "cannot attach the time scale");
      made.clear();
      time.close();
      g.close();
      H5::Group root = file.openGroup("/");
      if (root.attrExists("compensated")) root.removeAttr("compensated");
      StringAttr(root, "compensated", description);
      file.flush(H5F_SCOPE_GLOBAL);
      file.close();
    } catch (const H5::Exception& e) {
      g_hdf5_write_failed = true;
      throw IoError(path, "HDF5 write failed: " + e.getDetailMsg());
    }
  });
}

Hdf5Log ReadHdf5SegmentInThisProcess(const std::string& path, const std::string& segment) {
  try {
    H5::Exception::dontPrint();
    RequireRegularInput(path, "an HDF5 file");
    if (!H5::H5File::isHdf5(path)) throw std::invalid_argument(path + ": not an HDF5 file");
    H5::H5File f(path, H5F_ACC_RDONLY);
    return ReadSegment(f, path, segment);
  } catch (const H5::Exception& e) {
    throw IoError(path, "cannot read HDF5: " + e.getDetailMsg());
  }
}

namespace {

// The child's answer on the pipe: a tag, then the five vectors or a message.
enum : char { kLog = 'L', kBadInput = 'A', kIo = 'I', kOther = 'E' };

bool WriteAll(int fd, const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

bool ReadAll(int fd, void* data, size_t n) {
  char* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t r = read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<size_t>(r);
  }
  return true;
}

#if defined(__SANITIZE_ADDRESS__)
#define XMR_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define XMR_ADDRESS_SANITIZER 1
#endif
#endif

// The child's memory: what it has, plus kHdf5ReaderMemoryBytes for the largest log the limits
// allow (5 datasets of 10^8 doubles) and HDF5's buffers. Not under the address sanitizer, whose
// shadow memory needs terabytes of address space.
void BoundChildMemory() {
#ifndef XMR_ADDRESS_SANITIZER
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  unsigned long pages = 0;
  if (!f) return;
  const bool ok = std::fscanf(f, "%lu", &pages) == 1;
  std::fclose(f);
  if (!ok) return;
  const double now = static_cast<double>(pages) * static_cast<double>(sysconf(_SC_PAGESIZE));
  struct rlimit rl {};
  rl.rlim_cur = rl.rlim_max = static_cast<rlim_t>(now + kHdf5ReaderMemoryBytes);
  setrlimit(RLIMIT_AS, &rl);
#endif
}

[[noreturn]] void ChildReads(int fd, const std::string& path, const std::string& segment) {
  alarm(static_cast<unsigned>(kHdf5ReadTimeoutSeconds));  // a file that makes HDF5 loop
  BoundChildMemory();                                     // or allocate without end
  char tag = kOther;
  std::string message;
  try {
    const Hdf5Log log = ReadHdf5SegmentInThisProcess(path, segment);
    tag = kLog;
    bool ok = WriteAll(fd, &tag, 1);
    for (const auto* v : {&log.x, &log.y, &log.y_comp, &log.time, &log.position, &log.field_channel,
                          &log.distance}) {
      const uint64_t n = v->size();
      ok = ok && WriteAll(fd, &n, sizeof n) && WriteAll(fd, v->data(), n * sizeof(double));
    }
    const uint64_t units = log.units.size();
    ok = ok && WriteAll(fd, &units, sizeof units);
    for (const auto& [name, unit] : log.units)
      for (const std::string* s : {&name, &unit}) {
        const uint64_t n = s->size();
        ok = ok && WriteAll(fd, &n, sizeof n) && WriteAll(fd, s->data(), n);
      }
    _exit(ok ? 0 : 1);
  } catch (const IoError& e) {
    tag = kIo;
    message = e.what();
  } catch (const std::invalid_argument& e) {
    tag = kBadInput;
    message = e.what();
  } catch (const std::exception& e) {
    message = path + ": " + e.what();
  }
  const uint64_t n = message.size();
  const bool ok = WriteAll(fd, &tag, 1) && WriteAll(fd, &n, sizeof n) &&
                  WriteAll(fd, message.data(), message.size());
  _exit(ok ? 0 : 1);
}

}  // namespace

Hdf5Log ReadHdf5Segment(const std::string& path, const std::string& segment) {
  // Debian's HDF5 library (1.10) crashes on some malformed files (fuzzing found them: tests/fuzz/
  // corpus/hdf5/crash_*). The file is parsed in a child process, so that a crash, a hang or a
  // runaway allocation inside the library is an error naming the file, never the end of ours.
  int fds[2];
  if (pipe(fds) != 0) throw IoError(path, "cannot create a pipe to read HDF5");
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    throw IoError(path, "cannot start the HDF5 reader process");
  }
  if (pid == 0) {
    close(fds[0]);
    ChildReads(fds[1], path, segment);
  }
  close(fds[1]);
  char tag = 0;
  Hdf5Log log;
  std::string message;
  bool ok = ReadAll(fds[0], &tag, 1);
  if (ok && tag == kLog) {
    for (auto* v : {&log.x, &log.y, &log.y_comp, &log.time, &log.position, &log.field_channel,
                    &log.distance}) {
      uint64_t n = 0;
      ok = ok && ReadAll(fds[0], &n, sizeof n) && n <= kMaxHdf5LogSamples;
      if (!ok) break;
      v->resize(n);
      ok = ReadAll(fds[0], v->data(), n * sizeof(double));
    }
    uint64_t units = 0;
    ok = ok && ReadAll(fds[0], &units, sizeof units) && units <= 7;
    for (uint64_t i = 0; ok && i < units; ++i) {
      std::string name, unit;
      for (std::string* s : {&name, &unit}) {
        uint64_t n = 0;
        ok = ok && ReadAll(fds[0], &n, sizeof n) && n <= kMaxUnitLength;
        if (!ok) break;
        s->resize(n);
        ok = ReadAll(fds[0], s->data(), n);
      }
      if (ok) log.units.emplace_back(name, unit);
    }
  } else if (ok) {
    uint64_t n = 0;
    ok = ReadAll(fds[0], &n, sizeof n) && n < (1u << 20);
    if (ok) {
      message.resize(n);
      ok = ReadAll(fds[0], message.data(), n);
    }
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    throw IoError(path, sig == SIGALRM
                            ? "the HDF5 library did not finish reading it in " +
                                  std::to_string(kHdf5ReadTimeoutSeconds) +
                                  " s; expected a well-formed HDF5 file"
                            : "the HDF5 library crashed reading it (signal " + std::to_string(sig) +
                                  "): the file is malformed; expected a well-formed HDF5 file");
  }
  if (!ok || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw IoError(path, "the HDF5 reader process failed");
  const std::string rest =
      message.rfind(path + ": ", 0) == 0 ? message.substr(path.size() + 2) : message;
  switch (tag) {
    case kLog:
      return log;
    case kBadInput:
      throw std::invalid_argument(message);
    case kIo:
      throw IoError(path, rest);
    default:
      throw std::runtime_error(message);
  }
}

}  // namespace xmr::io
