#include "io/hdf5_dataset.h"

#include <H5Cpp.h>

#include <stdexcept>

#include "common/errors.h"
#include "common/version.h"
#include "io/files.h"
#include "io/scenario_yaml.h"

namespace xmr::io {
using sim::SegmentData;
using sim::Simulation;
namespace {

void StringAttr(H5::H5Object& obj, const char* name, const std::string& value) {
  const H5::StrType t(H5::PredType::C_S1, value.empty() ? 1 : value.size());
  H5::Attribute a = obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR));
  a.write(t, value.empty() ? std::string(" ") : value);
}

void Dataset(H5::Group& g, const char* name, const std::vector<double>& data, hsize_t cols,
             const char* units, const char* description) {
  const hsize_t rows = cols == 1 ? data.size() : data.size() / cols;
  const hsize_t dims[2] = {rows, cols};
  H5::DataSpace space(cols == 1 ? 1 : 2, dims);
  H5::DSetCreatPropList dcpl;
  H5Pset_obj_track_times(dcpl.getId(), false);
  H5::DataSet ds = g.createDataSet(name, H5::PredType::IEEE_F64LE, space, dcpl);
  if (!data.empty()) ds.write(data.data(), H5::PredType::NATIVE_DOUBLE);
  StringAttr(ds, "units", units);
  StringAttr(ds, "description", description);
}

void WriteSegment(H5::H5File& f, const char* name, const SegmentData& d, const char* what) {
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  const hid_t gid = H5Gcreate2(f.getId(), name, H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (gid < 0) throw H5::GroupIException("H5Gcreate2", std::string("cannot create group ") + name);
  {
    H5::Group g(gid);  // takes its own reference; ours is released below
    StringAttr(g, "description", what);
    Dataset(g, "time", d.time_s, 1, "s", "time of each sample");
    Dataset(g, "position", d.position_m, 1, "m",
            "head position along the scale (field angle in rad for uniform fields)");
    Dataset(g, "x", d.x_deg, 1, "deg", "reference electrical angle, [0, 360)");
    Dataset(g, "y", d.y_deg, 1, "deg", "decoded sensor output, electrical angle, [0, 360)");
    Dataset(g, "y_comp", d.y_comp_deg, 1, "deg", "compensated output, electrical angle, [0, 360)");
    std::vector<double> field, sig;
    for (const auto& v : d.field) field.insert(field.end(), {v.x(), v.y(), v.z()});
    for (const auto& v : d.signals_V) sig.insert(sig.end(), {v.x(), v.y()});
    Dataset(g, "field", field, 3, "A/m",
            "applied field at the chip centre (x along, y across, z up)");
    Dataset(g, "magnetization_angle", d.magnetization_deg, 1, "deg",
            "film mean magnetization angle, film frame");
    Dataset(g, "signals", sig, 2, "V", "ADC readings of bridge channels A (cos) and B (sin)");
  }
  H5Gclose(gid);
}

std::vector<double> ReadVector(H5::Group& g, const std::string& name, const std::string& path) {
  if (!g.nameExists(name)) throw std::invalid_argument(path + ": missing dataset '" + name + "'");
  H5::DataSet ds = g.openDataSet(name);
  H5::DataSpace sp = ds.getSpace();
  if (sp.getSimpleExtentNdims() != 1)
    throw std::invalid_argument(path + ": dataset '" + name + "' is not 1-D");
  hsize_t n = 0;
  sp.getSimpleExtentDims(&n);
  std::vector<double> v(n);
  if (n) ds.read(v.data(), H5::PredType::NATIVE_DOUBLE);
  return v;
}

}  // namespace

bool IsHdf5Path(const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  return ext == ".h5" || ext == ".hdf5";
}

void WriteSimulationHdf5(const std::string& path, const Simulation& sim, bool overwrite) {
  WriteAtomicallyToPath(path, overwrite, [&](const std::string& tmp) {
    try {
      H5::Exception::dontPrint();
      H5::FileCreatPropList fcpl;
      H5Pset_obj_track_times(fcpl.getId(), false);  // the root group's times, too
      H5::FileAccPropList fapl;
      H5Pset_libver_bounds(fapl.getId(), H5F_LIBVER_V18, H5F_LIBVER_V18);
      H5::H5File f(tmp, H5F_ACC_TRUNC, fcpl, fapl);
      H5::Group root = f.openGroup("/");
      StringAttr(root, "scenario", ScenarioToYaml(sim.scenario));
      StringAttr(root, "seed", std::to_string(sim.scenario.seed));
      StringAttr(root, "version", kVersion);
      StringAttr(root, "description",
                 "xmrsim virtual encoder dataset: calibration sweep and validation run");
      WriteSegment(f, "calibration", sim.calibration,
                   "the paper's calibration sweep: one way, turn, back");
      WriteSegment(f, "validation", sim.validation,
                   "validation run over the range with changes of direction");
      f.close();
    } catch (const H5::Exception& e) {
      throw IoError(path, "HDF5 write failed: " + e.getDetailMsg());
    }
  });
}

Hdf5Log ReadHdf5Segment(const std::string& path, const std::string& segment) {
  try {
    H5::Exception::dontPrint();
    if (!H5::H5File::isHdf5(path)) throw std::invalid_argument(path + ": not an HDF5 file");
    H5::H5File f(path, H5F_ACC_RDONLY);
    if (!f.nameExists(segment))
      throw std::invalid_argument(path + ": missing group '/" + segment + "'");
    H5::Group g = f.openGroup(segment);
    Hdf5Log log;
    log.x = ReadVector(g, "x", path);
    log.y = ReadVector(g, "y", path);
    if (g.nameExists("y_comp")) log.y_comp = ReadVector(g, "y_comp", path);
    if (g.nameExists("time")) log.time = ReadVector(g, "time", path);
    if (g.nameExists("position")) log.position = ReadVector(g, "position", path);
    if (log.x.size() != log.y.size())
      throw std::invalid_argument(path + ": x and y differ in length");
    return log;
  } catch (const H5::Exception& e) {
    throw IoError(path, "cannot read HDF5: " + e.getDetailMsg());
  }
}

}  // namespace xmr::io
