#pragma once
// AMR and TMR Wheatstone bridges read from the films' magnetization (film frame).
//
// AMR element: R = R0 + dR (m . i)^2 = R0 + dR cos^2(theta_M - theta_I), i the current direction
// (element orientation plus barber-pole angle). Two full bridges of elements at theta_I =
// {90, 0 | 0, 90} and {135, 45 | 45, 135} deg give
//   V_A / Vcc = dR cos(2 theta) / (2 R0 + dR),   V_B / Vcc = dR sin(2 theta) / (2 R0 + dR).
// TMR junction: G = (Gp + Gap)/2 + (Gp - Gap)/2 (m . r), r the pinned reference direction,
// TMR = (Gp - Gap)/Gap. Full bridges of references {0, 180 | 180, 0} and {90, 270 | 270, 90} deg
// give V / Vcc = TMR/(2 + TMR) (cos theta, sin theta); each half-bridge swings by the same
// TMR/(2 + TMR) peak to peak. A finite exchange-bias field H_eb lets the reference tilt towards
// the applied field: r = unit(H_eb r_pin + H_inplane).
// Slots of a full bridge: 0 top-left, 1 bottom-left, 2 top-right, 3 bottom-right; the output is
// V_left - V_right with V_mid = Vcc R_bottom / (R_top + R_bottom).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "xmrsim/sensor/film_state.h"

namespace xmr::sensor {

enum class BridgeKind { kAmr, kTmr };
// How the two channels are made. kOrientation, an angle sensor's: channel B's elements are
// channel A's turned by 45 deg (AMR) or its references by 90 deg (TMR), all at one place.
// kPosition, a scale or pole-wheel sensor's: channel B is built like channel A and sits a
// quarter of the electrical period behind it along the travel (BridgeOptions::quarter_period_m),
// where the field has turned by a quarter of an electrical period (docs/pipeline.md).
enum class BridgeLayout { kOrientation, kPosition };

struct BridgeElement {
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  // position on the chip [m]
  double axis_rad = 0.0;    // AMR: element orientation; TMR: pinned reference direction [rad]
  double barber_rad = 0.0;  // AMR: barber-pole current angle relative to the element [rad]
  int channel = 0;          // 0 = A (cos), 1 = B (sin)
  int slot = 0;             // 0..3, see above
};

struct BridgeOptions {
  BridgeKind kind = BridgeKind::kAmr;
  double r0_ohm = 1000.0;            // AMR base resistance R0 [ohm]
  double dr_over_r0 = 0.027;         // AMR magnetoresistance dR/R0 [1], >= 0
  bool barber_poles = false;         // AMR layout with barber poles (+-45 deg) on x-oriented strips
  double rp_ohm = 10e3;              // TMR parallel-state resistance [ohm]
  double tmr_ratio = 1.0;            // TMR ratio (Rap - Rp)/Rp [1], > 0
  double exchange_bias_A_per_m = 0;  // TMR reference pinning field; 0 = rigid reference
  // TMR interlayer (Neel) coupling of the free layer to its reference: a bias field along each
  // junction's reference direction that the film of that junction feels [A/m]; 0 = none.
  double free_layer_coupling_A_per_m = 0;
  // Element offsets on the chip [m], one per element in layout order (8 elements), or empty
  // (all at the chip centre).
  std::vector<Eigen::Vector3d> element_offsets_m = {};
  BridgeLayout layout = BridgeLayout::kOrientation;
  // kPosition: channel B's elements lie this far along -x (the travel) from channel A's, a
  // quarter of the electrical period [m]; 0 < value <= 10 mm.
  double quarter_period_m = 0;
  bool IsValid(std::string* why) const;
};

class Bridges {
 public:
  explicit Bridges(const BridgeOptions& options);  // throws on invalid options
  const std::vector<BridgeElement>& elements() const { return elements_; }
  const BridgeOptions& options() const { return o_; }
  // Resistance of element e [ohm] for its film's moments and in-plane field h (film frame)
  // [A/m]. An element reads only the film's moments: AMR <(m.i)^2> from the second moments, TMR
  // <m.r> from the mean.
  double Resistance(int e, const FilmMoments& film, const Eigen::Vector2d& h) const;
  double Resistance(int e, const FilmState& film, const Eigen::Vector2d& h) const;
  // (V_A, V_B) / Vcc for one film (and in-plane field) per element, in layout order.
  Eigen::Vector2d Output(const FilmMoments* const* films,
                         const Eigen::Vector2d* const* fields) const;
  Eigen::Vector2d Output(const std::vector<FilmState>& films,
                         const std::vector<Eigen::Vector2d>& fields) const;
  // Peak output / Vcc of an ideal bridge: dR/(2 R0 + dR) (AMR) or TMR/(2 + TMR).
  double IdealAmplitude() const;
  // Electrical periods per field turn: 2 (AMR reads 2 theta) or 1 (TMR).
  int electrical_per_field_turn() const { return o_.kind == BridgeKind::kAmr ? 2 : 1; }

 private:
  BridgeOptions o_;
  std::vector<BridgeElement> elements_;
  std::vector<Eigen::Vector2d> read_dir_;  // per element: AMR current direction, TMR reference
};

// A film state of one fully saturated grain at in-plane angle theta (ideal film).
FilmState SaturatedFilm(double theta_rad);

}  // namespace xmr::sensor
