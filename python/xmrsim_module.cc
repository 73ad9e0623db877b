// The Python module `xmrsim` (pybind11): the compensator and the virtual encoder from numpy.
// It calls the same cores as the command line (app/commands.h, app/support.h), so that its
// results equal the CLI's bit for bit; errors raise ValueError (bad input, the CLI's exit 2),
// OSError (files) or RuntimeError, with the CLI's messages. docs/python.md.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "xmrsim/app/commands.h"
#include "xmrsim/app/support.h"
#include "xmrsim/common/errors.h"
#include "xmrsim/common/format.h"
#include "xmrsim/common/version.h"
#include "xmrsim/compensator/batch/batch.h"
#include "xmrsim/compensator/lagging_domain.h"
#include "xmrsim/compensator/metrics.h"
#include "xmrsim/io/params_json.h"
#include "xmrsim/io/scenario_yaml.h"
#include "xmrsim/sim/encoder.h"
#include "xmrsim/sim/pipeline.h"
#include "xmrsim/sim/scenario.h"

namespace py = pybind11;
namespace cmp = xmr::compensator;
using nlohmann::json;

namespace {

using Array = py::array_t<double, py::array::c_style>;

// A 1-D float64 array: as it is when contiguous (no copy), else a contiguous copy (a column of a
// 2-D array); any other dtype or shape is a ValueError naming it. The holder keeps it alive.
struct View {
  py::array holder;
  std::span<const double> span;
  View(const py::handle& obj, const char* name) {
    // As numpy libraries take arrays: anything numpy.asarray reads (lists, pandas Series, any
    // real dtype), converted to contiguous float64; complex, text, objects and booleans are no
    // angles (TypeError), nor is an array of another shape (ValueError).
    const py::module_ np = py::module_::import("numpy");
    py::array a;
    try {
      a = np.attr("asarray")(obj);
    } catch (const py::error_already_set& e) {
      throw py::type_error(std::string(name) + ": not an array of numbers (" + e.what() + ")");
    }
    const char kind = a.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u')
      throw py::type_error(std::string(name) + ": dtype " + std::string(py::str(a.dtype())) +
                           (kind == 'c' ? " (complex)" : "") +
                           "; expected real numbers (a float or integer dtype)");
    if (a.ndim() != 1)
      throw std::invalid_argument(std::string(name) + ": expected a 1-D array, got " +
                                  std::to_string(a.ndim()) + " dimensions");
    holder = np.attr("ascontiguousarray")(a, py::arg("dtype") = "float64");
    span = {static_cast<const double*>(holder.data()), static_cast<size_t>(holder.shape(0))};
  }
  size_t size() const { return span.size(); }
};

void SameLength(const View& x, const View& y) {
  if (x.size() != y.size())
    throw std::invalid_argument("x and y: " + std::to_string(x.size()) + " and " +
                                std::to_string(y.size()) + " values; expected the same length");
}

py::object FromJson(const json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

Array ToArray(const std::vector<double>& v) {
  Array a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// Calibrated parameters with the calibration's summary: what `calibrate -o PARAMS.json` writes.
struct Params {
  xmr::io::StoredParams stored;
  std::string json_text;  // the file's text, as the CLI writes it (with the summary)
  static Params FromJson(const std::string& text, const std::string& name) {
    Params p;
    p.stored = xmr::io::ParseParamsJson(text, name);  // a schedule too (compensate's schedule=)
    p.json_text = text;
    return p;
  }
};

// domains= and modulation_order=: a whole number from 1, or "auto" (0 for the library).
int OrderArg(const py::handle& v, const char* name) {
  if (py::isinstance<py::str>(v)) {
    if (v.cast<std::string>() == "auto") return 0;
  } else if (py::isinstance<py::int_>(v) && !py::isinstance<py::bool_>(v)) {
    // The range is the command line's, checked where both meet it (CalibrateLogs).
    const long long n = v.cast<long long>();
    if (n >= 1 && n <= std::numeric_limits<int>::max()) return static_cast<int>(n);
  }
  throw std::invalid_argument(std::string(name) + " = " + py::repr(v).cast<std::string>() +
                              "; expected a whole number >= 1, or 'auto'");
}

Params Calibrate(const py::handle& x, const py::handle& y, const py::handle& domains,
                 std::optional<double> length, const std::string& method, const std::string& model,
                 const std::string& model_input, const std::string& mode,
                 std::optional<double> period, const std::string& unit, int common_mode_period,
                 double min_self_check_gain, const py::handle& modulation_order,
                 std::optional<py::tuple> holdout, bool refine, int max_domains, int filter,
                 const std::string& source) {
  xmr::app::CalibrateCommand c;
  c.input = source;
  c.domains = OrderArg(domains, "domains");
  c.length = length.value_or(0.0);
  c.method = method;
  c.model = model;
  c.model_input = model_input;
  c.mode = mode;
  c.format.period = period ? *period : -1.0;  // None: the unit's own (360 deg, 2 pi rad)
  c.format.unit = unit;
  c.common_mode_periods = common_mode_period;
  c.min_self_check_gain = min_self_check_gain;
  c.modulation_order = OrderArg(modulation_order, "modulation_order");
  c.refine = refine;
  c.max_domains = max_domains;
  c.filter_window = filter;
  const auto xs = View(x, "x"), ys = View(y, "y");
  SameLength(xs, ys);
  // A sample's place, as the command line's file:line; a message about the whole log (no
  // sample: an index past the end) names the log.
  auto at = [](const std::string& n, size_t size, const std::string& log) {
    return [n, size, log](size_t k) { return k < size ? n + "[" + std::to_string(k) + "]" : log; };
  };
  const xmr::app::LogArrays sweep{
      source,
      {xs.span.begin(), xs.span.end()},
      {ys.span.begin(), ys.span.end()},
      at("y", ys.size(), source == "python" ? "calibrate(x, y)" : source)};
  std::optional<xmr::app::LogArrays> hold;
  if (holdout) {
    if (holdout->size() != 2)
      throw std::invalid_argument("holdout: expected a tuple (x, y) of the held-out log");
    const auto hx = View((*holdout)[0], "holdout x"), hy = View((*holdout)[1], "holdout y");
    SameLength(hx, hy);
    c.holdout = "holdout";
    hold = xmr::app::LogArrays{"holdout",
                               {hx.span.begin(), hx.span.end()},
                               {hy.span.begin(), hy.span.end()},
                               at("holdout y", hy.size(), "holdout (x, y)")};
  }
  xmr::app::CalibrationOutcome r;
  {
    py::gil_scoped_release release;
    r = xmr::app::CalibrateLogs(c, sweep, hold ? &*hold : nullptr);
  }
  return Params::FromJson(r.params_json, source);
}

// threads=: 0 = every core; else 1 to 4 x the hardware threads, as the command line's -j.
int ThreadsArg(int threads, const char* fn) {
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (threads == 0) return hw;
  if (threads < 1 || threads > 4 * hw)
    throw std::invalid_argument(std::string(fn) + ": threads=" + std::to_string(threads) +
                                "; expected 1 to " + std::to_string(4 * hw) +
                                " (4 x the hardware threads), or 0 = every core");
  return threads;
}

// out=: two preallocated arrays the results go into (numpy's convention), so that a long log's
// outputs need not be allocated and faulted in on every call.
Array OutArray(const py::handle& a, const char* name, size_t n, const View& y) {
  if (!py::isinstance<py::array>(a))
    throw py::type_error(std::string(name) + ": expected a numpy array of float64");
  py::array arr = py::reinterpret_borrow<py::array>(a);
  if (arr.dtype().kind() != 'f' || arr.itemsize() != 8)
    throw py::type_error(std::string(name) + ": dtype " + std::string(py::str(arr.dtype())) +
                         "; expected float64");
  if (arr.ndim() != 1 || static_cast<size_t>(arr.shape(0)) != n)
    throw std::invalid_argument(std::string(name) + ": expected a 1-D array of " +
                                std::to_string(n) + " values (y's length)");
  if (!(arr.flags() & py::array::c_style) || !arr.writeable())
    throw std::invalid_argument(std::string(name) + ": expected a contiguous, writeable array");
  const auto* lo = static_cast<const char*>(arr.data());
  const auto* ylo = reinterpret_cast<const char*>(y.span.data());
  if (lo < ylo + 8 * n && ylo < lo + 8 * n)
    throw std::invalid_argument(std::string(name) + ": shares memory with y; expected its own");
  return py::reinterpret_borrow<Array>(arr);
}

py::tuple Compensate(const Params& p, const py::handle& y, std::optional<std::string> mode,
                     bool wrap, int threads, const std::string& initial_state, const py::handle& x,
                     const py::handle& out, const py::handle& schedule) {
  const auto ys = View(y, "y");
  if (p.stored.schedule && schedule.is_none())
    throw std::invalid_argument(
        "compensate: a scheduled model (over " + p.stored.schedule->variable +
        "); expected schedule= its value (a fixed install) or an array of it per sample");
  if (!p.stored.schedule && !schedule.is_none())
    throw std::invalid_argument(
        "compensate: schedule= given, but the model is one fixed model, not a schedule");
  if (p.stored.schedule && mode)
    throw std::invalid_argument("compensate: a scheduled model has no mode= to choose");
  const cmp::CompensationMode m =
      mode && !p.stored.schedule ? cmp::ParseMode(*mode, p.stored.model_input) : p.stored.mode;
  if (p.stored.schedule && initial_state != "auto" && initial_state != "neutral")
    throw std::invalid_argument("initial_state '" + initial_state +
                                "': a scheduled model starts neutral; expected auto or neutral");
  cmp::InitialState start = cmp::InitialState::kNeutral;
  if (p.stored.schedule) {
    // A scheduled model starts neutral (as the command line's).
  } else if (x.is_none()) {
    start = xmr::app::ResolveInitialState(initial_state, p.stored.params, m, {}, ys.span).state;
  } else {
    const auto xs = View(x, "x");
    SameLength(xs, ys);
    start =
        xmr::app::ResolveInitialState(initial_state, p.stored.params, m, xs.span, ys.span).state;
  }
  Array yc, eh;
  if (out.is_none()) {
    yc = Array(static_cast<py::ssize_t>(ys.size()));
    eh = Array(static_cast<py::ssize_t>(ys.size()));
  } else {
    if (!py::isinstance<py::tuple>(out) || py::len(out) != 2)
      throw py::type_error("out: expected a tuple (y_comp, e_hat) of two float64 arrays");
    const py::tuple o = py::reinterpret_borrow<py::tuple>(out);
    yc = OutArray(o[0], "out[0] (y_comp)", ys.size(), ys);
    eh = OutArray(o[1], "out[1] (e_hat)", ys.size(), ys);
    if (yc.data() == eh.data())
      throw std::invalid_argument("out: y_comp and e_hat are the same array; expected two");
  }
  const int t = ThreadsArg(threads, "compensate");
  size_t bad = 0;
  if (p.stored.schedule) {
    const cmp::ScheduledParams& sc = *p.stored.schedule;
    std::vector<double> sv;
    if (py::isinstance<py::float_>(schedule) || py::isinstance<py::int_>(schedule)) {
      sv = {schedule.cast<double>()};
    } else {
      const auto v = View(schedule, "schedule");
      if (v.size() != ys.size())
        throw std::invalid_argument("schedule: " + std::to_string(v.size()) + " values for " +
                                    std::to_string(ys.size()) +
                                    " samples; expected one value, or one per sample");
      sv.assign(v.span.begin(), v.span.end());
    }
    if (!std::all_of(sv.begin(), sv.end(), [](double v) { return std::isfinite(v); }))
      throw std::invalid_argument("schedule: a value that is not finite; expected " + sc.variable +
                                  " [" + sc.variable_unit + "]");
    size_t outside = 0;
    for (double v : sv) outside += sc.InRange(v) ? 0 : 1;
    {
      py::gil_scoped_release release;
      bad = xmr::app::CompensateScheduledArrays(
          sc, ys.span, sv, wrap, {yc.mutable_data(), ys.size()}, {eh.mutable_data(), ys.size()});
    }
    if (outside > 0)
      PyErr_WarnEx(PyExc_RuntimeWarning,
                   (std::to_string(sv.size() == 1 ? ys.size() : outside) + " of " +
                    std::to_string(ys.size()) + " samples have " + sc.variable +
                    " outside the calibrated range [" + xmr::FormatDouble(sc.values.front()) +
                    ", " + xmr::FormatDouble(sc.values.back()) + "] " + sc.variable_unit +
                    ": the nearest end set compensated them")
                       .c_str(),
                   1);
  } else {
    py::gil_scoped_release release;  // the batch path on the numpy buffers, no copy
    bad = xmr::app::CompensateArrays(p.stored.params, m, ys.span, t, size_t{1} << 16, wrap,
                                     {yc.mutable_data(), ys.size()}, {eh.mutable_data(), ys.size()},
                                     start);
  }
  if (bad < ys.size())
    throw std::invalid_argument(
        "y[" + std::to_string(bad) +
        "]: the compensated value is not finite (y = " + std::to_string(ys.span[bad]) + ")");
  return py::make_tuple(yc, eh);
}

py::object Hme(const py::handle& x, const py::handle& y, const py::handle& y_comp,
               std::optional<double> period, const std::string& unit,
               std::optional<double> period_length_mm, double grid_step) {
  const auto xs = View(x, "x"), ys = View(y, "y");
  SameLength(xs, ys);
  xmr::app::LogFormat f;  // validated as `xmrsim hme` validates --unit, --period, --period-length
  f.unit = unit;
  f.period = period ? *period : -1.0;
  f.period_length_mm = period_length_mm.value_or(0.0);
  if (!(f.period_length_mm >= 0) || !std::isfinite(f.period_length_mm))
    throw std::invalid_argument("period_length_mm = " + xmr::FormatDouble(f.period_length_mm) +
                                "; expected a length >= 0 [mm] (0 or None: none)");
  if (!(grid_step >= 0) || !std::isfinite(grid_step))
    throw std::invalid_argument("grid_step = " + xmr::FormatDouble(grid_step) +
                                "; expected a step >= 0 [unit] (0: at the samples)");
  cmp::HmeOptions o = xmr::app::HmeOptionsFor(f, f.Period());
  o.grid_step = grid_step;
  std::vector<std::string> cols{"y"};
  std::vector<cmp::HmeResult> res;
  auto rate = [&](const std::string& name, std::span<const double> v) {
    const cmp::HmeResult r = cmp::ComputeHme(xs.span, v, o);
    if (!r.valid) throw std::invalid_argument("hme(x, " + name + "): " + r.message);
    res.push_back(r);
  };
  rate("y", ys.span);
  if (!y_comp.is_none()) {
    const auto yc = View(y_comp, "y_comp");
    SameLength(xs, yc);
    cols.push_back("y_comp");
    rate("y_comp", yc.span);
  }
  cmp::GainInterval interval;
  if (!y_comp.is_none())
    interval = cmp::BootstrapGain(xs.span, ys.span, View(y_comp, "y_comp").span, o);
  return FromJson(xmr::app::HmeReportJson(cols, res, unit, interval));
}

py::object Suitability(const py::handle& x, const py::handle& y, std::optional<double> period,
                       double settle_length, double max_relative_spread, const std::string& unit) {
  const auto xs = View(x, "x"), ys = View(y, "y");
  SameLength(xs, ys);
  xmr::app::SuitabilityCommand c;  // checked as `xmrsim suitability` checks its options
  c.format.unit = unit;
  c.format.period = period ? *period : -1.0;  // None: the unit's own
  c.settle_length = settle_length;
  c.max_relative_spread = max_relative_spread;
  const cmp::SuitabilityOptions o = xmr::app::SuitabilityOptionsOf(c);
  const auto r = cmp::Suitability(xs.span, ys.span, o);
  if (!r.valid) throw std::invalid_argument(r.message);
  nlohmann::json j = xmr::app::SuitabilityJson(r, unit);
  j["model_family_limit"] = xmr::app::FamilyLimitOnSweepJson(xs.span, ys.span, o.period);
  return FromJson(j);
}

xmr::sim::Scenario LoadScenario(const std::string& path_or_text, const py::dict& set) {
  // A YAML text holds a newline or a ':'; anything else is a path (as `xmrsim run PATH`).
  const bool text =
      path_or_text.find('\n') != std::string::npos || path_or_text.find(": ") != std::string::npos;
  std::vector<std::string> sets;
  for (const auto& kv : set) {
    // Python's True/False as YAML's true/false; numbers and strings as they print.
    const std::string v = py::isinstance<py::bool_>(kv.second)
                              ? (kv.second.cast<bool>() ? "true" : "false")
                              : std::string(py::str(kv.second));
    sets.push_back(std::string(py::str(kv.first)) + "=" + v);
  }
  if (!text) return xmr::app::ScenarioOf(path_or_text, sets);
  xmr::sim::Scenario s = xmr::io::ParseScenario(path_or_text, "<text>");
  for (const auto& kv : sets) {  // as ScenarioOf does for a file
    const auto eq = kv.find('=');
    xmr::sim::SetScenarioKey(&s, kv.substr(0, eq), kv.substr(eq + 1), "set " + kv.substr(0, eq));
  }
  if (!sets.empty()) xmr::sim::ValidateScenario(s, "set");
  return s;
}

py::dict SegmentDict(const xmr::sim::SegmentData& d) {
  py::dict out, units;
  auto col = [&](const char* name, const std::vector<double>& v, const char* unit) {
    out[name] = ToArray(v);
    units[name] = unit;
  };
  col("time", d.time_s, "s");
  col("position", d.position_m, "m");
  col("x", d.x_deg, "deg");
  col("y", d.y_deg, "deg");
  col("amplitude_ratio", d.amplitude_ratio, "1");
  col("film_saturation", d.film_saturation, "1");
  col("field_channel", d.field_channel_T, "T");  // as the HDF5 file's datasets
  col("distance", d.distance_m, "m");
  const size_t n = d.x_deg.size(), films = static_cast<size_t>(d.films);
  py::array_t<double> field({static_cast<py::ssize_t>(n), py::ssize_t{3}});
  py::array_t<double> signals({static_cast<py::ssize_t>(n), py::ssize_t{2}});
  py::array_t<double> mag({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(films)});
  auto f = field.mutable_unchecked<2>();
  auto s = signals.mutable_unchecked<2>();
  auto m = mag.mutable_unchecked<2>();
  for (size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) f(k, c) = d.field[k][c];
    s(k, 0) = d.signals_V[k].x();
    s(k, 1) = d.signals_V[k].y();
    for (size_t g = 0; g < films; ++g) m(k, g) = d.magnetization_deg[k * films + g];
  }
  out["field"] = field;
  units["field"] = "A/m";
  out["signals"] = signals;
  units["signals"] = "V";
  out["magnetization_angle"] = mag;
  units["magnetization_angle"] = "deg";
  out["units"] = units;
  return out;
}

xmr::sim::Simulation SimulateScenario(const xmr::sim::Scenario& s, int threads) {
  xmr::sim::SimulateOptions o;
  o.encoder.threads = ThreadsArg(threads, "simulate");
  py::gil_scoped_release release;
  return xmr::sim::Simulate(s, o);
}

// The streaming encoder with the model it runs (EncoderState keeps a reference to it).
class Encoder {
 public:
  Encoder(const xmr::sim::Scenario& s, double x_el0_deg, double t0_s)
      : model_(std::make_unique<xmr::sim::EncoderModel>(s)),
        state_(std::make_unique<xmr::sim::EncoderState>(*model_, x_el0_deg, t0_s)) {}
  double Step(double x_el_deg, double t_s) { return state_->StepElectrical(x_el_deg, t_s).y_deg; }

 private:
  std::unique_ptr<xmr::sim::EncoderModel> model_;
  std::unique_ptr<xmr::sim::EncoderState> state_;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "The compiled core of the xmrsim package: import xmrsim, whose functions carry the "
      "signatures and documentation (python/xmrsim/__init__.py).";
  auto& file_error = py::register_exception<xmr::IoError>(m, "FileError", PyExc_OSError);
  file_error.attr("__doc__") =
      "A file that cannot be read or written (an OSError): the message names the file and why, "
      "as the command line's exit status 1.";

  m.attr("__version__") = xmr::kVersion;  // as `xmrsim --version`
  py::class_<Params>(m, "Params",
                     R"(A Lagging-domain model: lags, weights and the calibration's summary.

What ``xmrsim calibrate -o`` writes and ``xmrsim compensate --params`` reads. Equal models
compare equal; a model pickles (multiprocessing) and hashes.

Parameters
----------
phi : array_like, 1-D
    The operators' lags [unit], ascending.
w : array_like, 1-D
    Their weights (one per lag; sum |w| < 1 for a model that feeds the output back).
period : float, default 360
    The period [unit] (0 for lengths).
unit : {"deg", "rad", "mm", "um", "m"}
length : float, default 0
    The loop length L the model was calibrated for [unit] (0: not known).

Attributes
----------
phi, w : numpy.ndarray
    Lags [unit] and weights.
domains : int
    N, the number of operators.
period, length : float
    [unit].
unit, mode : str
summary : dict
    The calibration's summary (t1, t2, L, warnings, the fit, the self-check); {} for a model
    built here.
compensable : bool
    False when the calibration refused to hand out a model (it is then the identity).
schedule : dict or None
    For a scheduled model (``xmrsim calibrate --schedule``): the variable, its unit and the
    sets' values; compensate it with ``compensate(..., schedule=VALUE or per-sample array)``.

Examples
--------
>>> p = xmrsim.Params([5.0, 10.0], [0.01, 0.005])
>>> p.domains, p.unit
(2, 'deg')
>>> xmrsim.Params.from_json(p.to_json()) == p
True
)")
      .def(py::init([](const py::handle& phi, const py::handle& w, double period,
                       const std::string& unit, double length) {
             // A plain model from its lags and weights, as a parameters file would hold it.
             const auto ph = View(phi, "phi"), wv = View(w, "w");
             if (ph.size() != wv.size())
               throw std::invalid_argument("phi and w: " + std::to_string(ph.size()) + " and " +
                                           std::to_string(wv.size()) +
                                           " values; expected one weight per lag");
             const json j = {{"format", "xmrsim-lagging-domain"},
                             {"version", xmr::kVersion},
                             {"unit", unit},
                             {"period", period},
                             {"domains", ph.size()},
                             {"phi", std::vector<double>(ph.span.begin(), ph.span.end())},
                             {"w", std::vector<double>(wv.span.begin(), wv.span.end())},
                             {"length", length},
                             {"mode", "feed_output"},
                             {"model_input", "output"}};
             return Params::FromJson(j.dump(2), "Params(phi, w)");
           }),
           py::arg("phi"), py::arg("w"), py::kw_only(), py::arg("period") = 360.0,
           py::arg("unit") = "deg", py::arg("length") = 0.0,
           "A plain Lagging-domain model from its lags phi [unit] and weights w.")
      .def_static(
          "from_json",
          [](const py::object& source) {
            // A path (str or os.PathLike), a file object, or the text itself.
            if (py::hasattr(source, "read")) {
              const py::object text = source.attr("read")();
              const std::string t = py::isinstance<py::bytes>(text)
                                        ? text.cast<std::string>()
                                        : py::str(text).cast<std::string>();
              return Params::FromJson(t, "<file>");
            }
            const std::string s = py::str(py::module_::import("os").attr("fspath")(source));
            if (s.find('{') == std::string::npos) {  // a path
              const std::string t = py::module_::import("pathlib")
                                        .attr("Path")(s)
                                        .attr("read_text")()
                                        .cast<std::string>();
              return Params::FromJson(t, s);
            }
            return Params::FromJson(s, "<json>");
          },
          py::arg("source"),
          R"(Parameters from a ``calibrate -o`` file.

Parameters
----------
source : str, os.PathLike or file object
    The file's path, an open file, or the JSON text itself.

Returns
-------
Params

Raises
------
ValueError
    The text is not a parameters file (the message names the key and what it expects).
FileError
    The file cannot be read.
)")
      .def(
          "to_json", [](const Params& p) { return p.json_text; },
          "The JSON text ``xmrsim calibrate -o`` writes for the same inputs (str).")
      .def_property_readonly("domains",
                             [](const Params& p) { return p.stored.params.num_domains(); })
      .def_property_readonly("phi", [](const Params& p) { return ToArray(p.stored.params.phi); })
      .def_property_readonly("w", [](const Params& p) { return ToArray(p.stored.params.w); })
      .def_property_readonly("length", [](const Params& p) { return p.stored.length; })
      .def_property_readonly("period", [](const Params& p) { return p.stored.params.period; })
      .def_property_readonly("unit", [](const Params& p) { return p.stored.unit; })
      .def_property_readonly(
          "mode", [](const Params& p) { return std::string(cmp::ToString(p.stored.mode)); })
      .def_property_readonly(
          "summary",
          [](const Params& p) {
            const json j = json::parse(p.json_text);
            return FromJson(j.value("calibration", json::object()));
          },
          "the calibration's summary (t1, t2, L, warnings, fit, self-check)")
      .def_property_readonly(
          "schedule",
          [](const Params& p) -> py::object {
            if (!p.stored.schedule) return py::none();
            const cmp::ScheduledParams& sc = *p.stored.schedule;
            py::dict d;
            d["variable"] = sc.variable;
            d["unit"] = sc.variable_unit;
            d["values"] = ToArray(sc.values);
            return d;
          },
          "None, or for a scheduled model {'variable', 'unit', 'values'}: what the sets are "
          "calibrated over and at which values")
      .def_property_readonly("compensable",
                             [](const Params& p) {
                               return json::parse(p.json_text)
                                   .value("calibration", json::object())
                                   .value("compensable", true);
                             })
      .def(
          "inverse",
          [](const Params& p) {
            Params q = p;
            q.stored.params = cmp::InverseOf(p.stored.params);
            q.stored.mode = cmp::CompensationMode::kInverse;
            q.json_text = xmr::io::ParamsToJson(q.stored, nullptr);
            return q;
          },
          "The exact inverse model (mode 'inverse'); ValueError if the model has none.")
      .def("__repr__",
           [](const Params& p) -> std::string {
             if (p.stored.schedule) {
               const cmp::ScheduledParams& sc = *p.stored.schedule;
               std::string v;
               for (size_t i = 0; i < sc.values.size(); ++i)
                 v += (i ? ", " : "") + xmr::FormatDouble(sc.values[i]);
               return "<xmrsim.Params: a schedule of " + std::to_string(sc.num_sets()) +
                      " sets over " + sc.variable + " [" + sc.variable_unit + "] at " + v + ">";
             }
             std::string phi, w;
             for (size_t i = 0; i < p.stored.params.phi.size(); ++i) {
               phi += (i ? ", " : "") + xmr::FormatDouble(p.stored.params.phi[i]);
               w += (i ? ", " : "") + xmr::FormatDouble(p.stored.params.w[i]);
             }
             return "xmrsim.Params(phi=[" + phi + "], w=[" + w +
                    "], period=" + xmr::FormatDouble(p.stored.params.period) + ", unit='" +
                    p.stored.unit + "', length=" + xmr::FormatDouble(p.stored.length) + ")" +
                    (p.stored.params.modulation.empty() ? "" : "  # with a position model");
           })
      .def("__eq__",
           [](const Params& a, const py::object& other) {
             return py::isinstance<Params>(other) && a.json_text == other.cast<Params>().json_text;
           })
      .def("__hash__", [](const Params& p) { return std::hash<std::string>()(p.json_text); })
      .def(py::pickle([](const Params& p) { return py::make_tuple(p.json_text); },
                      [](const py::tuple& t) {
                        if (t.size() != 1)
                          throw std::invalid_argument("Params: a pickled state of 1 item");
                        return Params::FromJson(t[0].cast<std::string>(), "<pickle>");
                      }));

  m.def("calibrate", &Calibrate, py::arg("x"), py::arg("y"), py::kw_only(),
        py::arg("domains") = "auto", py::arg("length") = py::none(),
        py::arg("method") = "whole_sweep", py::arg("model") = "plain", py::arg("input") = "output",
        py::arg("mode") = "auto", py::arg("period") = py::none(), py::arg("unit") = "deg",
        py::arg("common_mode_period") = 0, py::arg("min_self_check_gain") = 0.15,
        py::arg("modulation_order") = 2, py::arg("holdout") = py::none(), py::arg("refine") = false,
        py::arg("max_domains") = 0, py::arg("filter") = 0, py::arg("source") = "python",
        "calibrate on one down-turn-up sweep, as `xmrsim calibrate` (same options, same bits); "
        "holdout=(x, y): chooses model='position', scores refine's search and verifies the "
        "model (one that makes the held-out log worse is refused: the identity, compensable "
        "False)");
  m.def("compensate", &Compensate, py::arg("params"), py::arg("y"), py::kw_only(),
        py::arg("mode") = py::none(), py::arg("wrap") = false, py::arg("threads") = 1,
        py::arg("initial_state") = "auto", py::arg("x") = py::none(), py::arg("out") = py::none(),
        py::arg("schedule") = py::none(),
        "(y_comp, e_hat) as `xmrsim compensate` (the batch path for long arrays, no copy); "
        "initial_state: 'auto' (inferred from the first motion when the reference x is given, "
        "else neutral), 'neutral', 'up' or 'down'");
  m.def("hme", &Hme, py::arg("x"), py::arg("y"), py::arg("y_comp") = py::none(), py::kw_only(),
        py::arg("period") = py::none(), py::arg("unit") = "deg",
        py::arg("period_length_mm") = py::none(), py::arg("grid_step") = 0.0,
        "the hysteresis impact of a log, as `xmrsim hme --json`: the passes compared at every "
        "sample position both directions cover (grid_step > 0: on a regular grid instead)");
  m.def("suitability", &Suitability, py::arg("x"), py::arg("y"), py::kw_only(),
        py::arg("period") = py::none(), py::arg("settle_length") = 0.0,
        py::arg("max_relative_spread") = 0.25, py::arg("unit") = "deg",
        "the paper's suitability test, as `xmrsim suitability --json` (period None: the "
        "unit's own, 360 deg or 2 pi rad)");

  py::class_<xmr::sim::Scenario>(m, "Scenario", R"(A resolved scenario (from xmrsim.load_scenario).

Attributes
----------
name : str
seed : int
    The seed of every random stream of the run.

Examples
--------
>>> s = xmrsim.load_scenario()
>>> "scale:" in s.to_yaml()
True
)")
      .def(
          "to_yaml", [](const xmr::sim::Scenario& s) { return xmr::io::ScenarioToYaml(s); },
          "Every key of the scenario, resolved, as YAML text (str).")
      .def_property_readonly("name", [](const xmr::sim::Scenario& s) { return s.name; })
      .def_property_readonly("seed", [](const xmr::sim::Scenario& s) { return s.seed; });
  m.def("load_scenario", &LoadScenario, py::arg("path_or_text") = "", py::arg("set") = py::dict(),
        "a scenario file (\"\" = the built-in default) or YAML text, then set={'key': value} "
        "as `--set key=value`");
  m.def(
      "simulate",
      [](const xmr::sim::Scenario& s, int threads) {
        const xmr::sim::Simulation sim = SimulateScenario(s, threads);
        py::dict d;
        d["calibration"] = SegmentDict(sim.calibration);
        d["validation"] = SegmentDict(sim.validation);
        d["films"] = sim.films;
        return d;
      },
      py::arg("scenario"), py::kw_only(), py::arg("threads") = 1,
      "the datasets of `xmrsim simulate` as numpy arrays: {'calibration': {...}, "
      "'validation': {...}}, each with its 'units'");
  m.def(
      "run",
      [](const xmr::sim::Scenario& s) {
        json j;
        {
          py::gil_scoped_release release;
          xmr::sim::Simulation sim = xmr::sim::Simulate(s);
          const xmr::sim::RunReport r = xmr::sim::CalibrateAndCompensate(&sim);
          j = xmr::app::ReportJson(sim, r);
        }
        return FromJson(j);
      },
      py::arg("scenario"), "simulate, calibrate, compensate and rate: `xmrsim run`'s report.json");

  py::class_<Encoder>(m, "Encoder", R"(The streaming encoder of a scenario: one sample per step().

Parameters
----------
scenario : Scenario
x_el0_deg : float, default 0
    The reference electrical angle the films start saturated along [deg].
t0_s : float, default 0
    The start time [s].

Examples
--------
>>> enc = xmrsim.Encoder(xmrsim.load_scenario())
>>> y = enc.step(10.0, 1e-3)   # the decoded angle [deg] at 10 deg, 1 ms
)")
      .def(py::init<const xmr::sim::Scenario&, double, double>(), py::arg("scenario"),
           py::arg("x_el0_deg") = 0.0, py::arg("t0_s") = 0.0,
           "Films saturated along the field at x_el0_deg [deg] and time t0_s [s], as every run "
           "starts.")
      .def("step", &Encoder::Step, py::arg("x_el_deg"), py::arg("t_s"),
           "Advance to the reference electrical angle x_el_deg [deg] at time t_s [s]; returns "
           "the decoded y [deg].");

  // For the Python-overhead benchmark: in C++, timed inside the module [s], into buffers
  // allocated and touched beforehand. what = "core": compensate's whole core (y_comp and e_hat,
  // CompensateArrays); "batch": the batch path alone (y_comp).
  m.def(
      "_time_batch",
      [](const Params& p, const py::handle& y, int threads, const std::string& what) {
        const View ys(y, "y");
        std::vector<double> yc(ys.size(), 0.0), eh(ys.size(), 0.0);
        py::gil_scoped_release release;
        const auto t0 = std::chrono::steady_clock::now();
        if (what == "core")
          xmr::app::CompensateArrays(p.stored.params, p.stored.mode, ys.span, threads,
                                     size_t{1} << 16, false, yc, eh);
        else
          cmp::CompensateLogAuto(p.stored.params, p.stored.mode, ys.span, yc, threads);
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      },
      py::arg("params"), py::arg("y"), py::arg("threads") = 1, py::arg("what") = "batch");
}
