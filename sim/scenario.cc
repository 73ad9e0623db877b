#include "xmrsim/sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "xmrsim/common/constants.h"
#include "xmrsim/common/format.h"

namespace xmr::sim {
namespace {

constexpr double kDeg = kDegToRad;
constexpr double kMilliTesla = kAPerMPerMilliTesla;  // mT -> A/m
constexpr double kInf = std::numeric_limits<double>::infinity();

// One scenario key: how to read it from YAML, write it back, and set it from a sweep.
struct Key {
  std::string path;
  std::string accepts;  // the values it accepts, as the reference lists them
  std::function<void(Scenario&, const std::string& text, const std::string& where)> parse;
  std::function<std::string(const Scenario&)> print;
};

double ParseNumber(const std::string& text, const std::string& where, const std::string& key) {
  double v = 0;
  if (!ParseFinite(text, &v))
    throw std::invalid_argument(where + ": key '" + key + "': '" + text +
                                "' is not a finite number");
  return v;
}

// A number stored as yaml_value * factor in a double, with limits on the YAML value.
Key Num(std::string path, std::function<double&(Scenario&)> ref, double factor, double lo,
        double hi, bool lo_open = false) {
  Key k;
  k.path = path;
  {
    std::ostringstream a;
    a << (lo_open ? "> " : ">= ") << lo;
    if (hi < kInf) a << " and <= " << hi;
    k.accepts = a.str();
  }
  k.parse = [=](Scenario& s, const std::string& text, const std::string& where) {
    const double v = ParseNumber(text, where, path);
    if (v < lo || (lo_open && v == lo) || v > hi) {
      std::ostringstream m;
      m << where << ": key '" << path << "' = " << text << "; expected " << (lo_open ? "> " : ">= ")
        << lo;
      if (hi < kInf) m << " and <= " << hi;
      throw std::invalid_argument(m.str());
    }
    ref(s) = v * factor;
  };
  k.print = [=](const Scenario& s) { return FormatDouble(ref(const_cast<Scenario&>(s)) / factor); };
  return k;
}

Key Int(std::string path, std::function<int&(Scenario&)> ref, int lo, int hi) {
  Key k;
  k.path = path;
  k.accepts = "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
  k.parse = [=](Scenario& s, const std::string& text, const std::string& where) {
    const double v = ParseNumber(text, where, path);
    if (v != std::floor(v) || v < lo || v > hi)
      throw std::invalid_argument(where + ": key '" + path + "' = " + text +
                                  "; expected a whole number from " + std::to_string(lo) + " to " +
                                  std::to_string(hi));
    ref(s) = static_cast<int>(v);
  };
  k.print = [=](const Scenario& s) { return std::to_string(ref(const_cast<Scenario&>(s))); };
  return k;
}

// A whole number from lo, or "auto" (stored as 0): a model order the data may choose.
Key IntOrAuto(std::string path, std::function<int&(Scenario&)> ref, int lo, int hi) {
  Key k = Int(path, ref, lo, hi);
  k.accepts = "auto, or " + k.accepts;
  const auto parse = k.parse;
  k.parse = [=](Scenario& s, const std::string& text, const std::string& where) {
    if (text == "auto") {
      ref(s) = 0;
      return;
    }
    try {
      parse(s, text, where);
    } catch (const std::invalid_argument&) {
      throw std::invalid_argument(where + ": key '" + path + "' = " + text +
                                  "; expected auto or a whole number from " + std::to_string(lo) +
                                  " to " + std::to_string(hi));
    }
  };
  k.print = [=](const Scenario& s) {
    const int v = ref(const_cast<Scenario&>(s));
    return v == 0 ? std::string("auto") : std::to_string(v);
  };
  return k;
}

Key Bool(std::string path, std::function<bool&(Scenario&)> ref) {
  Key k;
  k.path = path;
  k.accepts = "true, false";
  k.parse = [=](Scenario& s, const std::string& text, const std::string& where) {
    if (text == "true")
      ref(s) = true;
    else if (text == "false")
      ref(s) = false;
    else
      throw std::invalid_argument(where + ": key '" + path + "' = " + text +
                                  "; expected true or false");
  };
  k.print = [=](const Scenario& s) {
    return std::string(ref(const_cast<Scenario&>(s)) ? "true" : "false");
  };
  return k;
}

template <typename E>
Key Enum(std::string path, std::function<E&(Scenario&)> ref,
         std::vector<std::pair<std::string, E>> names) {
  Key k;
  k.path = path;
  for (const auto& [n, v] : names) k.accepts += (k.accepts.empty() ? "" : ", ") + n;
  k.parse = [=](Scenario& s, const std::string& text, const std::string& where) {
    for (const auto& [n, v] : names)
      if (n == text) {
        ref(s) = v;
        return;
      }
    std::string all;
    for (const auto& [n, v] : names) all += (all.empty() ? "" : ", ") + n;
    throw std::invalid_argument(where + ": key '" + path + "' = " + text + "; expected one of " +
                                all);
  };
  k.print = [=](const Scenario& s) {
    for (const auto& [n, v] : names)
      if (v == ref(const_cast<Scenario&>(s))) return n;
    return std::string("?");
  };
  return k;
}

Key Text(std::string path, std::function<std::string&(Scenario&)> ref) {
  Key k;
  k.path = path;
  k.accepts = "text";
  k.parse = [=](Scenario& s, const std::string& text, const std::string&) { ref(s) = text; };
  k.print = [=](const Scenario& s) {  // single-quoted YAML, so that "" and ': ' survive
    std::string q = "'";
    for (char c : ref(const_cast<Scenario&>(s)))
      q += c == '\'' ? std::string("''") : std::string(1, c);
    return q + "'";
  };
  return k;
}

const std::vector<Key>& Keys() {
  using S = Scenario;
  static const std::vector<Key> keys = [] {
    std::vector<Key> k;
    k.push_back(Text("name", [](S& s) -> std::string& { return s.name; }));
    k.push_back(Key{"seed", "a whole number from 0 to 9e15",
                    [](S& s, const std::string& t, const std::string& w) {
                      const double v = ParseNumber(t, w, "seed");
                      if (v < 0 || v != std::floor(v) || v > 9.0e15)
                        throw std::invalid_argument(w + ": key 'seed' = " + t +
                                                    "; expected a whole number >= 0");
                      s.seed = static_cast<uint64_t>(v);
                    },
                    [](const S& s) { return std::to_string(s.seed); }});
    k.push_back(Enum<sensor::BridgeKind>(
        "sensor", [](S& s) -> sensor::BridgeKind& { return s.sensor; },
        {{"amr", sensor::BridgeKind::kAmr}, {"tmr", sensor::BridgeKind::kTmr}}));
    k.push_back(Enum<FieldSourceKind>("field_source",
                                      [](S& s) -> FieldSourceKind& { return s.field_source; },
                                      {{"scale", FieldSourceKind::kScale},
                                       {"rotating", FieldSourceKind::kRotating},
                                       {"linear", FieldSourceKind::kLinear},
                                       {"step", FieldSourceKind::kStep}}));
    // Scale and read head.
    k.push_back(Num(
        "scale.pole_length_mm", [](S& s) -> double& { return s.scale.pole_length_m; }, 1e-3, 0,
        1000, true));
    k.push_back(Num(
        "scale.thickness_mm", [](S& s) -> double& { return s.scale.thickness_m; }, 1e-3, 0, 1000,
        true));
    k.push_back(Num(
        "scale.remanence_T", [](S& s) -> double& { return s.scale.remanence_T; }, 1, 0, 3, true));
    k.push_back(
        Bool("scale.soft_iron_backing", [](S& s) -> bool& { return s.scale.soft_iron_backing; }));
    k.push_back(Num(
        "scale.transition_width_mm", [](S& s) -> double& { return s.scale.transition_width_m; },
        1e-3, 0, 1000));
    k.push_back(Enum<ScaleModel>("scale.model", [](S& s) -> ScaleModel& { return s.scale_model; },
                                 {{"series", ScaleModel::kSeries},
                                  {"strips", ScaleModel::kStrips},
                                  {"cuboids", ScaleModel::kCuboids}}));
    k.push_back(Num(
        "scale.width_mm", [](S& s) -> double& { return s.scale_width_m; }, 1e-3, 0, 1e4, true));
    k.push_back(Int(
        "scale.poles", [](S& s) -> int& { return s.scale_poles; }, 1, 100000));
    k.push_back(Num(
        "scale.pitch_sigma_um", [](S& s) -> double& { return s.imperfections.pitch_sigma_m; }, 1e-6,
        0, 1e4));
    k.push_back(Num(
        "scale.magnetization_sigma",
        [](S& s) -> double& { return s.imperfections.magnetization_sigma; }, 1, 0, 1));
    k.push_back(Num(
        "scale.distance_mm", [](S& s) -> double& { return s.head.distance_m; }, 1e-3, 0, 50, true));
    k.push_back(Num(
        "scale.lateral_offset_mm", [](S& s) -> double& { return s.head.lateral_offset_m; }, 1e-3,
        -1e3, 1e3));
    k.push_back(Num(
        "scale.yaw_deg", [](S& s) -> double& { return s.head.yaw_rad; }, kDeg, -90, 90));
    k.push_back(Num(
        "scale.pitch_tilt_deg", [](S& s) -> double& { return s.head.pitch_tilt_rad; }, kDeg, -20,
        20));
    k.push_back(Num(
        "scale.roll_tilt_deg", [](S& s) -> double& { return s.head.roll_tilt_rad; }, kDeg, -20,
        20));
    k.push_back(Num(
        "scale.runout_amplitude_um", [](S& s) -> double& { return s.head.runout_amplitude_m; },
        1e-6, 0, 1e4));
    k.push_back(Num(
        "scale.runout_period_mm", [](S& s) -> double& { return s.head.runout_period_m; }, 1e-3, 0,
        1e6));
    // Uniform fields.
    k.push_back(Num(
        "rotating.field_mT", [](S& s) -> double& { return s.rotating_field_A_per_m; }, kMilliTesla,
        0, 1e4, true));
    k.push_back(Num(
        "rotating.frequency_Hz", [](S& s) -> double& { return s.rotating_frequency_Hz; }, 1, 0, 1e9,
        true));
    k.push_back(Num(
        "linear.direction_deg", [](S& s) -> double& { return s.linear_direction_rad; }, kDeg, -360,
        360));
    k.push_back(Num(
        "linear.amplitude_mT", [](S& s) -> double& { return s.linear_amplitude_A_per_m; },
        kMilliTesla, 0, 1e4, true));
    k.push_back(Num(
        "step.field_mT", [](S& s) -> double& { return s.step_field_A_per_m; }, kMilliTesla, 0,
        1e4));
    k.push_back(Num(
        "step.direction_deg", [](S& s) -> double& { return s.step_direction_rad; }, kDeg, -360,
        360));
    k.push_back(Num(
        "step.initial_angle_deg", [](S& s) -> double& { return s.step_initial_angle_rad; }, kDeg,
        -360, 360));
    k.push_back(Num(
        "step.duration_ns", [](S& s) -> double& { return s.step_duration_s; }, 1e-9, 0, 1e9, true));
    k.push_back(Int(
        "step.samples", [](S& s) -> int& { return s.step_samples; }, 2, 10000000));
    // Film.
    k.push_back(
        Enum<FilmSolver>("film.solver", [](S& s) -> FilmSolver& { return s.solver; },
                         {{"quasi_static", FilmSolver::kQuasiStatic}, {"llg", FilmSolver::kLlg}}));
    k.push_back(Enum<FilmModel>("film.model", [](S& s) -> FilmModel& { return s.film_model; },
                                {{"stoner_wohlfarth", FilmModel::kStonerWohlfarth},
                                 {"jiles_atherton", FilmModel::kJilesAtherton}}));
    k.push_back(Num(
        "film.jiles_atherton.ms_kA_per_m",
        [](S& s) -> double& { return s.jiles_atherton.ms_A_per_m; }, 1e3, 0, 1e5, true));
    k.push_back(Num(
        "film.jiles_atherton.a_A_per_m", [](S& s) -> double& { return s.jiles_atherton.a_A_per_m; },
        1, 0, 1e7, true));
    k.push_back(Num(
        "film.jiles_atherton.k_A_per_m", [](S& s) -> double& { return s.jiles_atherton.k_A_per_m; },
        1, 0, 1e7, true));
    k.push_back(Num(
        "film.jiles_atherton.c", [](S& s) -> double& { return s.jiles_atherton.c; }, 1, 0, 1));
    k.push_back(Num(
        "film.jiles_atherton.alpha", [](S& s) -> double& { return s.jiles_atherton.alpha; }, 1, 0,
        1));
    k.push_back(Num(
        "film.jiles_atherton.ku_J_per_m3",
        [](S& s) -> double& { return s.jiles_atherton.ku_J_per_m3; }, 1, 0, 1e7));
    k.push_back(Num(
        "film.jiles_atherton.easy_axis_deg",
        [](S& s) -> double& { return s.jiles_atherton.easy_axis_deg; }, 1, -360, 360));
    k.push_back(Int(
        "film.grains", [](S& s) -> int& { return s.film.grains; }, 1, 100000));
    k.push_back(Num(
        "film.hk_median_mT", [](S& s) -> double& { return s.film.hk_median_A_per_m; }, kMilliTesla,
        0, 1e4));
    k.push_back(Num(
        "film.hk_sigma", [](S& s) -> double& { return s.film.hk_sigma; }, 1, 0, 5));
    k.push_back(Num(
        "film.hard_fraction", [](S& s) -> double& { return s.film.hard_fraction; }, 1, 0, 0.99));
    k.push_back(Int(
        "film.hard_grains", [](S& s) -> int& { return s.film.hard_grains; }, 1, 100000));
    k.push_back(Num(
        "film.hard_hk_median_mT", [](S& s) -> double& { return s.film.hard_hk_median_A_per_m; },
        kMilliTesla, 0, 1e4, true));
    k.push_back(Num(
        "film.hard_hk_sigma", [](S& s) -> double& { return s.film.hard_hk_sigma; }, 1, 0, 5));
    k.push_back(Bool("film.stratified", [](S& s) -> bool& { return s.film.stratified; }));
    k.push_back(Bool("film.hard_window", [](S& s) -> bool& { return s.film.hard_window; }));
    k.push_back(Enum<sensor::Ensemble>("film.ensemble",
                                       [](S& s) -> sensor::Ensemble& { return s.film.ensemble; },
                                       {{"grains", sensor::Ensemble::kGrains},
                                        {"edge_quadrature", sensor::Ensemble::kEdgeQuadrature}}));
    k.push_back(Int(
        "film.edge_nodes", [](S& s) -> int& { return s.film.edge_nodes; }, 1, 10000));
    k.push_back(Enum<sensor::StripEnds>("film.ends",
                                        [](S& s) -> sensor::StripEnds& { return s.film.ends; },
                                        {{"ignored", sensor::StripEnds::kIgnored},
                                         {"square", sensor::StripEnds::kSquare},
                                         {"rounded", sensor::StripEnds::kRounded}}));
    k.push_back(Int(
        "film.end_nodes", [](S& s) -> int& { return s.film.end_nodes; }, 1, 1000));
    k.push_back(Num(
        "film.array_gap_um", [](S& s) -> double& { return s.film.array_gap_m; }, 1e-6, 0, 1e5));
    k.push_back(Int(
        "film.hk_nodes", [](S& s) -> int& { return s.film.hk_nodes; }, 1, 1000));
    k.push_back(Int(
        "film.axis_nodes", [](S& s) -> int& { return s.film.axis_nodes; }, 1, 1000));
    k.push_back(Enum<sensor::EasyAxisDistribution>(
        "film.easy_axis", [](S& s) -> sensor::EasyAxisDistribution& { return s.film.easy_axis; },
        {{"normal", sensor::EasyAxisDistribution::kNormal},
         {"isotropic", sensor::EasyAxisDistribution::kIsotropic}}));
    k.push_back(Num(
        "film.easy_axis_mean_deg", [](S& s) -> double& { return s.film.easy_axis_mean_deg; }, 1,
        -360, 360));
    k.push_back(Enum<EasyAxisFrame>(
        "film.easy_axis_frame", [](S& s) -> EasyAxisFrame& { return s.easy_axis_frame; },
        {{"strip", EasyAxisFrame::kStrip}, {"chip", EasyAxisFrame::kChip}}));
    k.push_back(Num(
        "film.easy_axis_sigma_deg", [](S& s) -> double& { return s.film.easy_axis_sigma_deg; }, 1,
        0, 180));
    k.push_back(Num(
        "film.ms_kA_per_m", [](S& s) -> double& { return s.film.ms_A_per_m; }, 1e3, 0, 1e5, true));
    k.push_back(Num(
        "film.length_um", [](S& s) -> double& { return s.film.length_m; }, 1e-6, 0, 1e5, true));
    k.push_back(Num(
        "film.width_um", [](S& s) -> double& { return s.film.width_m; }, 1e-6, 0, 1e5, true));
    k.push_back(Num(
        "film.thickness_nm", [](S& s) -> double& { return s.film.thickness_m; }, 1e-9, 0, 1e6,
        true));
    k.push_back(Num(
        "film.coupling_mT", [](S& s) -> double& { return s.film.coupling_A_per_m; }, kMilliTesla,
        -1e3, 1e3));
    k.push_back(Num(
        "film.wall_propagation_mT", [](S& s) -> double& { return s.film.wall_propagation_A_per_m; },
        kMilliTesla, 0, 1e3));
    k.push_back(Num(
        "film.damping", [](S& s) -> double& { return s.film.damping; }, 1, 0, 100, true));
    k.push_back(Num(
        "film.llg_adiabatic_ratio", [](S& s) -> double& { return s.llg_adiabatic_ratio; }, 1, 0,
        0.1));
    // Bridges.
    k.push_back(Num(
        "bridge.r0_ohm", [](S& s) -> double& { return s.bridge.r0_ohm; }, 1, 0, 1e9, true));
    k.push_back(Num(
        "bridge.dr_over_r0", [](S& s) -> double& { return s.bridge.dr_over_r0; }, 1, 0, 10));
    k.push_back(Bool("bridge.barber_poles", [](S& s) -> bool& { return s.bridge.barber_poles; }));
    k.push_back(Enum<sensor::BridgeLayout>(
        "bridge.layout", [](S& s) -> sensor::BridgeLayout& { return s.bridge.layout; },
        {{"orientation", sensor::BridgeLayout::kOrientation},
         {"position", sensor::BridgeLayout::kPosition}}));
    k.push_back(Num(
        "bridge.rp_ohm", [](S& s) -> double& { return s.bridge.rp_ohm; }, 1, 0, 1e12, true));
    k.push_back(Num(
        "bridge.tmr_ratio", [](S& s) -> double& { return s.bridge.tmr_ratio; }, 1, 0, 100, true));
    k.push_back(Num(
        "bridge.exchange_bias_mT", [](S& s) -> double& { return s.bridge.exchange_bias_A_per_m; },
        kMilliTesla, 0, 1e4));
    // Electronics.
    k.push_back(Num(
        "bridge.free_layer_coupling_mT",
        [](S& s) -> double& { return s.bridge.free_layer_coupling_A_per_m; }, kMilliTesla, -1e3,
        1e3));
    k.push_back(Num(
        "electronics.supply_V", [](S& s) -> double& { return s.electronics.supply_V; }, 1, 0, 1000,
        true));
    k.push_back(Num(
        "electronics.gain", [](S& s) -> double& { return s.electronics.gain; }, 1, 0, 1e6, true));
    k.push_back(Num(
        "electronics.offset_a_mV", [](S& s) -> double& { return s.electronics.offset_V.x(); }, 1e-3,
        -1e4, 1e4));
    k.push_back(Num(
        "electronics.offset_b_mV", [](S& s) -> double& { return s.electronics.offset_V.y(); }, 1e-3,
        -1e4, 1e4));
    k.push_back(Num(
        "electronics.gain_mismatch", [](S& s) -> double& { return s.electronics.gain_mismatch; }, 1,
        -0.5, 0.5));
    k.push_back(Num(
        "electronics.phase_error_deg",
        [](S& s) -> double& { return s.electronics.phase_error_rad; }, kDeg, -40, 40));
    k.push_back(Num(
        "electronics.noise_nV_per_sqrtHz",
        [](S& s) -> double& { return s.electronics.noise_density_V_per_sqrtHz; }, 1e-9, 0, 1e9));
    k.push_back(Num(
        "electronics.bandwidth_kHz", [](S& s) -> double& { return s.electronics.bandwidth_Hz; },
        1e3, 0, 1e9, true));
    k.push_back(Int(
        "electronics.adc_bits", [](S& s) -> int& { return s.electronics.adc_bits; }, 1, 32));
    k.push_back(Num(
        "electronics.adc_range_V", [](S& s) -> double& { return s.electronics.adc_range_V; }, 1, 0,
        1000, true));
    k.push_back(Num(
        "electronics.sample_rate_kHz", [](S& s) -> double& { return s.electronics.sample_rate_Hz; },
        1e3, 0, 1e9, true));
    k.push_back(
        Bool("electronics.ellipse_correction", [](S& s) -> bool& { return s.ellipse_correction; }));
    k.push_back(Num(
        "electronics.min_amplitude_ratio", [](S& s) -> double& { return s.min_amplitude_ratio; }, 1,
        0, 1));
    k.push_back(Num(
        "electronics.min_field_mT", [](S& s) -> double& { return s.min_field_T; }, 1e-3, 0, 1e4));
    k.push_back(Num(
        "electronics.field_channel_noise_mT",
        [](S& s) -> double& { return s.field_channel_noise_T; }, 1e-3, 0, 1000));
    // Motion.
    k.push_back(Num(
        "motion.speed_mm_per_s", [](S& s) -> double& { return s.speed_m_per_s; }, 1e-3, 0, 1e7,
        true));
    k.push_back(Num(
        "motion.calibration.span_periods",
        [](S& s) -> double& { return s.calibration.span_periods; }, 1, 0, 1e4, true));
    k.push_back(Num(
        "motion.calibration.step_deg", [](S& s) -> double& { return s.calibration.step_deg; }, 1, 0,
        90, true));
    k.push_back(Num(
        "motion.calibration.turn_deg", [](S& s) -> double& { return s.calibration.turn_deg; }, 1, 0,
        359.999));
    k.push_back(Num(
        "motion.validation.span_periods", [](S& s) -> double& { return s.validation.span_periods; },
        1, 0, 1e4, true));
    k.push_back(Num(
        "motion.validation.step_deg", [](S& s) -> double& { return s.validation.step_deg; }, 1, 0,
        90, true));
    k.push_back(Int(
        "motion.validation.moves", [](S& s) -> int& { return s.validation.moves; }, 1, 100000));
    k.push_back(Num(
        "motion.validation.min_move_deg", [](S& s) -> double& { return s.validation.min_move_deg; },
        1, 0, 1e6));
    k.push_back(Enum<MotionProfile>("motion.validation.profile",
                                    [](S& s) -> MotionProfile& { return s.validation.profile; },
                                    {{"random", MotionProfile::kRandom},
                                     {"constant", MotionProfile::kConstant},
                                     {"sinusoidal", MotionProfile::kSinusoidal},
                                     {"csv", MotionProfile::kCsv}}));
    k.push_back(Int(
        "motion.validation.cycles", [](S& s) -> int& { return s.validation.cycles; }, 1, 100000));
    k.push_back(
        Text("motion.validation.csv", [](S& s) -> std::string& { return s.validation.csv; }));
    // Compensator.
    k.push_back(IntOrAuto(
        "compensator.domains", [](S& s) -> int& { return s.domains; }, 1, 4096));
    k.push_back(Num(
        "compensator.length_deg", [](S& s) -> double& { return s.length_deg; }, 1, 0, 359));
    k.push_back(Enum<compensator::ModelInput>(
        "compensator.input", [](S& s) -> compensator::ModelInput& { return s.model_input; },
        {{"output", compensator::ModelInput::kOutput},
         {"reference", compensator::ModelInput::kReference}}));
    k.push_back(Enum<std::string>(
        "compensator.mode", [](S& s) -> std::string& { return s.mode; },
        {{"auto", "auto"}, {"feed_output", "feed_output"}, {"inverse", "inverse"}}));
    k.push_back(Enum<compensator::CalibrationMethod>(
        "compensator.method",
        [](S& s) -> compensator::CalibrationMethod& { return s.calibration_method; },
        {{"whole_sweep", compensator::CalibrationMethod::kWholeSweep},
         {"paper", compensator::CalibrationMethod::kPaper}}));
    k.push_back(Enum<std::string>("compensator.model", [](S& s) -> std::string& { return s.model; },
                                  {{"plain", "plain"}, {"position", "position"}}));
    k.push_back(Int(
        "compensator.common_mode_periods", [](S& s) -> int& { return s.common_mode_periods; }, 0,
        16));
    k.push_back(IntOrAuto(
        "compensator.modulation_order", [](S& s) -> int& { return s.modulation_order; }, 1, 16));
    k.push_back(Int(
        "compensator.filter", [](S& s) -> int& { return s.filter_window; }, 0, 100000));
    k.push_back(Bool("compensator.refine", [](S& s) -> bool& { return s.refine; }));
    k.push_back(Int(
        "compensator.max_domains", [](S& s) -> int& { return s.max_domains; }, 1, 64));
    // Distance-scheduled compensation (compensator/schedule.h, docs/compensator.md).
    k.push_back(Int(
        "compensator.schedule.sets", [](S& s) -> int& { return s.schedule.sets; }, 0,
        compensator::ScheduledParams::kMaxSets));
    k.push_back(Num(
        "compensator.schedule.from_mm", [](S& s) -> double& { return s.schedule.from_m; }, 1e-3, 0,
        1e3));
    k.push_back(Num(
        "compensator.schedule.to_mm", [](S& s) -> double& { return s.schedule.to_m; }, 1e-3, 0,
        1e3));
    k.push_back(Num(
        "compensator.schedule.nominal_mm", [](S& s) -> double& { return s.schedule.nominal_m; },
        1e-3, 0, 1e3));
    k.push_back(Enum<std::string>("compensator.schedule.variable",
                                  [](S& s) -> std::string& { return s.schedule.variable; },
                                  {{"field_channel", "field_channel"}, {"distance", "distance"}}));
    k.push_back(Enum<compensator::ScheduleInterpolation>(
        "compensator.schedule.interpolation",
        [](S& s) -> compensator::ScheduleInterpolation& { return s.schedule.interpolation; },
        {{"geometric", compensator::ScheduleInterpolation::kGeometric},
         {"linear", compensator::ScheduleInterpolation::kLinear}}));
    return k;
  }();
  return keys;
}

const Key* FindKey(const std::string& path) {
  for (const auto& k : Keys())
    if (k.path == path) return &k;
  return nullptr;
}

std::string Leaf(const std::string& path) {
  const size_t dot = path.rfind('.');
  return dot == std::string::npos ? path : path.substr(dot + 1);
}

std::string Suggest(const std::string& path) {
  // The nearest known key in every section: by the edit distance of the whole path, or of its
  // last part against each key's ("film.distance_mm" -> "scale.distance_mm"); a typo of up to a
  // third of the name (at least 1) is suggested. Ties go to the longer shared prefix.
  if (path.size() > 200) return "";  // bounded work on hostile input
  const Key* best = nullptr;
  size_t best_d = SIZE_MAX, best_prefix = 0;
  const std::string leaf = Leaf(path);
  const size_t allowed = std::max<size_t>(1, leaf.size() / 3);
  auto apart = [](size_t a, size_t b) { return a > b ? a - b : b - a; };
  for (const auto& k : Keys()) {
    // The distance is at least the difference of the lengths: a key that cannot come within
    // `allowed` either way is skipped (a fuzzed file of unknown keys spent most of its time here).
    const std::string key_leaf = Leaf(k.path);
    if (apart(path.size(), k.path.size()) > allowed &&
        apart(leaf.size(), key_leaf.size()) > allowed)
      continue;
    const size_t d = std::min(EditDistance(path, k.path), EditDistance(leaf, key_leaf));
    size_t n = 0;
    while (n < k.path.size() && n < path.size() && k.path[n] == path[n]) ++n;
    if (d < best_d || (d == best_d && n > best_prefix)) best = &k, best_d = d, best_prefix = n;
  }
  return best && best_d <= allowed ? " (did you mean '" + best->path + "'?)" : "";
}

void ValidateModules(const Scenario& s, const std::string& src) {
  std::string why;
  auto check = [&](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(src + ": " + what + ": " + why);
  };
  check(s.scale.IsValid(&why), "scale");
  check(s.head.IsValid(&why), "read head");
  check(s.film.IsValid(&why), "film");
  if (s.film_model == FilmModel::kJilesAtherton)
    check(s.jiles_atherton.IsValid(&why), "film.jiles_atherton");
  if (s.film.ensemble == sensor::Ensemble::kEdgeQuadrature && s.solver == FilmSolver::kLlg)
    throw std::invalid_argument(src +
                                ": keys 'film.ensemble' = edge_quadrature and "
                                "'film.solver' = llg cannot be combined yet (the LLG film has one "
                                "shape field); expected film.solver: quasi_static");
  if (s.film.wall_propagation_A_per_m > 0 &&
      (s.solver != FilmSolver::kQuasiStatic || s.film_model != FilmModel::kStonerWohlfarth))
    throw std::invalid_argument(src + ": key 'film.wall_propagation_mT' = " +
                                (std::ostringstream()
                                 << std::setprecision(6)
                                 << s.film.wall_propagation_A_per_m / kMilliTesla)
                                    .str() +
                                ": wall motion is a rule of the quasi-static Stoner-Wohlfarth "
                                "film; expected film.solver: quasi_static and film.model: "
                                "stoner_wohlfarth (or film.wall_propagation_mT: 0)");
  if (s.bridge.layout == sensor::BridgeLayout::kPosition &&
      s.field_source != FieldSourceKind::kScale)
    throw std::invalid_argument(src +
                                ": key 'bridge.layout' = position places channel B a quarter of "
                                "the scale's electrical period behind channel A; it needs "
                                "field_source: scale (or bridge.layout: orientation)");
  if (s.schedule.sets != 0) {
    const ScheduleOptions& sc = s.schedule;
    if (sc.sets < 2)
      throw std::invalid_argument(src +
                                  ": key 'compensator.schedule.sets' = " + std::to_string(sc.sets) +
                                  "; expected 0 (off) or 2 and more calibration distances");
    if (!(sc.from_m > 0) || !(sc.to_m > sc.from_m))
      throw std::invalid_argument(
          src + ": keys 'compensator.schedule.from_mm' = " + FormatDouble(sc.from_m * 1e3) +
          " and 'to_mm' = " + FormatDouble(sc.to_m * 1e3) + "; expected 0 < from_mm < to_mm");
    if (s.field_source != FieldSourceKind::kScale)
      throw std::invalid_argument(src +
                                  ": key 'compensator.schedule.sets': distance scheduling needs "
                                  "field_source: scale");
    if (s.model != "plain" || s.refine ||
        compensator::ParseMode(s.mode, s.model_input) != compensator::CompensationMode::kFeedOutput)
      throw std::invalid_argument(src +
                                  ": key 'compensator.schedule.sets': a scheduled model is a "
                                  "plain feed-output model; expected compensator.model: plain, "
                                  "refine: false and an output-fed (feed_output) mode");
  }
  const sensor::BridgeOptions b = s.resolved_bridge();
  check(b.IsValid(&why), "bridge");
  check(s.electronics.IsValid(&why), "electronics");
  {
    const double swing =
        sensor::Bridges(b).IdealAmplitude() * s.electronics.supply_V * s.electronics.gain;
    const double room = s.electronics.adc_range_V - std::max(std::abs(s.electronics.offset_V.x()),
                                                             std::abs(s.electronics.offset_V.y()));
    if (swing > room) {
      std::ostringstream m;
      m << src << ": keys 'electronics.gain' and 'electronics.supply_V': the bridge swing " << swing
        << " V exceeds the ADC range +-" << s.electronics.adc_range_V
        << " V (less offsets); expected a lower gain";
      throw std::invalid_argument(m.str());
    }
  }
  if (s.validation.profile == MotionProfile::kCsv && s.validation.csv.empty())
    throw std::invalid_argument(src +
                                ": key 'motion.validation.profile' = csv needs "
                                "'motion.validation.csv' (a file with column x_deg)");
  if (!(360.0 * s.calibration.span_periods - s.calibration.turn_deg > 0.0))
    throw std::invalid_argument(src +
                                ": keys 'motion.calibration.span_periods' and "
                                "'motion.calibration.turn_deg': no travel before the turn; "
                                "expected turn_deg < span_periods * 360");
  if (s.validation.min_move_deg > 0.5 * 360.0 * s.validation.span_periods)
    throw std::invalid_argument(
        src + ": key 'motion.validation.min_move_deg' exceeds half the validation span");
}

}  // namespace

int Scenario::CommonModePeriods() const {
  if (common_mode_periods > 0) return common_mode_periods;
  return sensor == sensor::BridgeKind::kAmr ? 2 : 1;
}

double Scenario::period_length_m() const {
  if (field_source != FieldSourceKind::kScale) return 0.0;
  return sensor == sensor::BridgeKind::kAmr ? scale.pole_length_m : 2.0 * scale.pole_length_m;
}

sensor::BridgeOptions Scenario::resolved_bridge() const {
  sensor::BridgeOptions b = bridge;
  b.kind = sensor;
  if (b.layout == sensor::BridgeLayout::kPosition) b.quarter_period_m = 0.25 * period_length_m();
  return b;
}

Scenario DefaultScenario() {
  // amr_default: a permalloy AMR strip bridge over a 2 mm pole scale (Br 0.25 T) at 1.3 mm.
  // The elements are strips 20 um wide, 30 nm thick and 100 um long with semicircular ends,
  // whose hysteresis comes from their own geometry: the cells near an edge see a strong local
  // demagnetizing field, easy along the edge's tangent (the edge-domain quadrature,
  // docs/film.md), and no free parameter sets how much of the film is hard. The induced axis
  // is the chip's: set by one field across the wafer, each of the four strip directions meets
  // it at its own angle.
  Scenario s;
  s.name = "amr_default";
  s.head.distance_m = 1.3 * 1e-3;  // as the key distance_mm: 1.3 converts it, to the bit
  s.film.grains = 16;
  s.film.hk_median_A_per_m = 0.5 * kMilliTesla;
  s.film.hk_sigma = 0.3;
  s.film.easy_axis_sigma_deg = 5;
  s.film.ensemble = sensor::Ensemble::kEdgeQuadrature;
  s.film.ends = sensor::StripEnds::kRounded;
  s.film.width_m = 20 * 1e-6;  // as the keys width_um, length_um, thickness_nm convert them
  s.film.length_m = 100 * 1e-6;
  s.film.thickness_m = 30 * 1e-9;
  s.easy_axis_frame = EasyAxisFrame::kChip;
  // The quadrature: 96 edge nodes x (2 H_K x 2 axis strata) on the sides, 96 x 16 tangents on
  // the shared ends (doubling any count moves HME by about 3% at most over the working range;
  // docs/film.md).
  s.film.edge_nodes = 96;
  s.film.hk_nodes = 2;
  s.film.axis_nodes = 2;
  s.film.end_nodes = 16;
  s.electronics.noise_density_V_per_sqrtHz = 20e-9;
  s.calibration = {6.0, 2.0, 0, 0, MotionProfile::kRandom, 3, "", {}};
  s.validation = {6.0, 2.0, 24, 200.0, MotionProfile::kRandom, 3, "", {}};
  s.domains = 0;  // auto: N from the sweep's fit residual
  return s;
}

void SetScenarioValue(Scenario* s, const std::string& key, double value) {
  const Key* k = FindKey(key);
  if (!k) throw std::invalid_argument("--set: unknown key '" + key + "'" + Suggest(key));
  k->parse(*s, FormatDouble(value), "--set " + key);
  ValidateModules(*s, "--set " + key);
}

void SetScenarioKey(Scenario* s, const std::string& path, const std::string& text,
                    const std::string& where) {
  const Key* k = FindKey(path);
  if (!k) throw std::invalid_argument(where + ": unknown key '" + path + "'" + Suggest(path));
  k->parse(*s, text, where);
}

bool IsScenarioKey(const std::string& path) { return FindKey(path) != nullptr; }

bool IsScenarioGroup(const std::string& path) {
  const std::string prefix = path + ".";
  for (const auto& k : Keys())
    if (k.path.compare(0, prefix.size(), prefix) == 0) return true;
  return false;
}

std::vector<ScenarioKeyInfo> ScenarioSchema() {
  // Units are part of the key names: the suffix after the last quantity's underscore.
  static const std::vector<std::pair<std::string, std::string>> kUnits = {
      {"_kA_per_m", "kA/m"}, {"_A_per_m", "A/m"},     {"_J_per_m3", "J/m^3"},
      {"_mm_per_s", "mm/s"}, {"_deg_per_s", "deg/s"}, {"_mm", "mm"},
      {"_um", "um"},         {"_nm", "nm"},           {"_mT", "mT"},
      {"_T", "T"},           {"_deg", "deg"},         {"_Hz", "Hz"},
      {"_kHz", "kHz"},       {"_ohm", "ohm"},         {"_ns", "ns"},
      {"_us", "us"},         {"_ms", "ms"},           {"_s", "s"},
      {"_V", "V"},           {"_mV", "mV"},           {"_uV", "uV"},
      {"_K", "K"},           {"_bits", "bits"}};
  const Scenario d = DefaultScenario();
  std::vector<ScenarioKeyInfo> out;
  for (const auto& k : Keys()) {
    ScenarioKeyInfo info{k.path, "", k.accepts, k.print(d)};
    size_t best = 0;
    for (const auto& [suffix, unit] : kUnits)
      if (k.path.size() > suffix.size() && suffix.size() > best &&
          k.path.compare(k.path.size() - suffix.size(), suffix.size(), suffix) == 0)
        info.unit = unit, best = suffix.size();
    out.push_back(info);
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> ScenarioKeyValues(const Scenario& s) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& k : Keys()) out.emplace_back(k.path, k.print(s));
  return out;
}

void ValidateScenario(const Scenario& s, const std::string& source) { ValidateModules(s, source); }

}  // namespace xmr::sim
