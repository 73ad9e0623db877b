#pragma once
// The virtual encoder as a model and a state (the Pinocchio Model/Data split):
//   EncoderModel: immutable, built once from a scenario: field source, read head, the films and
//                 their layout on the chip, bridges, electronics settings, decoder.
//   EncoderState: what changes as the head moves: the films' magnetization (grain angles, or the
//                 LLG integrator), the electronics' noise stream, the decoder's Lissajous
//                 correction once fitted, the time.
// Step() advances one sample; Simulate (pipeline.h) is a loop of Step over the scenario's motion,
// so driving a state over the same trajectory gives the same bits. Memory is O(grains), not
// O(samples x grains). Several states may share one model (threads, sweeps).

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include "xmrsim/common/simd.h"
#include "xmrsim/sensor/decoder.h"
#include "xmrsim/sensor/sw_relax.h"
#include "xmrsim/sim/scenario.h"

namespace xmr::sim {

// Films on a chip: one per distinct element location and bias (at most one per element).
constexpr int kMaxFilms = 8;

// One sample of the encoder.
struct EncoderSample {
  double time_s = 0;                                // [s]
  double position = 0;                              // head position [m] (uniform fields: the
                                                    // field angle [rad])
  double x_el_deg = 0;                              // reference electrical angle [deg], unwrapped
  Eigen::Vector3d field = Eigen::Vector3d::Zero();  // applied field at the chip centre [A/m]
  Eigen::Vector2d signals_V = Eigen::Vector2d::Zero();  // ADC readings of channels A, B [V]
  double y_deg = 0;                                     // decoded output [deg], [0, 360)
  // Mean magnetization angle of every film, film frame [deg] (the first films() entries).
  std::array<double, kMaxFilms> magnetization_deg{};
  // What an encoder IC can monitor: the readings' vector length over the nominal amplitude of a
  // saturated film, offsets removed with the decoder's correction once fitted [1].
  double amplitude_ratio = 0;
  // What the simulator knows besides: the smallest |<m>| over the films (1 = saturated) [1].
  double film_saturation = 0;
  // The read head's field-magnitude channel (a 3-axis Hall element beside the bridge, the
  // scheduling signal of distance-scheduled compensation): |B| at the chip centre plus white
  // noise of electronics.field_channel_noise_mT, its own seeded stream [T].
  double field_channel_T = 0;
  // The true sensing distance of the chip centre, runout included [m] (0 for uniform fields).
  double distance_m = 0;
};

class EncoderModel {
 public:
  // With `share_end_cells` (the default), the strips of a chip-frame AMR film with rounded ends
  // solve their end cells once: seen from the chip they are one set (FilmOptions::
  // ends_tangent_offset_rad), so each strip adds the shared cells' moments to its sides'. The
  // same film either way, to the summation's rounding; false solves each strip's own copy.
  explicit EncoderModel(const Scenario& scenario,
                        bool share_end_cells = true);  // throws std::invalid_argument
  ~EncoderModel();
  EncoderModel(const EncoderModel&) = delete;
  EncoderModel& operator=(const EncoderModel&) = delete;

  const Scenario& scenario() const;
  int films() const;  // distinct films on the chip (location and bias), <= kMaxFilms
  // "film f: elements ..., at (x, y, z) um, bias (x, y) A/m" for dataset attributes.
  std::string FilmDescription(int f) const;
  int grains() const;  // over all films (shared end cells once)
  bool shares_end_cells() const;
  // The motion coordinate: electrical reference angle [deg, unwrapped] <-> head position [m]
  // (scale) or field angle [rad] (rotating; linear: the sweep coordinate in rad).
  double PositionOf(double x_el_deg) const;
  double ElectricalOf(double position) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

struct EncoderOptions {
  int threads = 1;  // threads across grain blocks (quasi-static, uncoupled); same bits for any
  SimdLevel kernels = sensor::kDefaultGrainKernels;  // same bits on every level
  // The quasi-static solver before the fast relaxation (ReferenceQuasiStaticSolver, one thread):
  // the baseline of benchmarks and of the agreement checks. Not bit-identical to the default.
  bool reference_solver = false;
};

class EncoderState {
 public:
  // The films start saturated along the field at the first sample (x_el0_deg, t0_s), as every
  // run of the simulator does; the electronics' noise stream starts from the scenario's seed.
  EncoderState(const EncoderModel& model, double x_el0_deg, double t0_s = 0.0,
               const EncoderOptions& options = {});
  ~EncoderState();
  EncoderState(EncoderState&&) noexcept;

  // Moves the head to the electrical reference angle x_el_deg [deg, unwrapped] at time t_s [s].
  EncoderSample StepElectrical(double x_el_deg, double t_s);
  // The same in the scenario's position coordinate (see EncoderModel::PositionOf).
  EncoderSample Step(double position, double t_s);
  // n samples at once: the same bits as n calls of StepElectrical; with options.threads > 1
  // the grain blocks of each film run in parallel over the n samples (from 64 samples on: a
  // single Step runs on the calling thread).
  void StepMany(const double* x_el_deg, const double* t_s, size_t n, EncoderSample* out);

  // The decoder's Lissajous correction (fitted on a calibration sweep); until set, y is
  // atan2(B, A) of the raw readings.
  void SetCorrection(const sensor::EllipseCorrection& correction);
  const std::optional<sensor::EllipseCorrection>& correction() const;
  // Decodes a reading with the current correction [deg, [0, 360)].
  double Decode(const Eigen::Vector2d& signals_V) const;
  // A reading's amplitude ratio (EncoderSample::amplitude_ratio) with the current correction.
  double AmplitudeRatio(const Eigen::Vector2d& signals_V) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace xmr::sim
