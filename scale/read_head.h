#pragma once
// Where the bridge elements sit: the read head's pose over the scale and each element's position
// on the chip. Real bridges spread their elements over a fraction of a pole, so each element sees
// its own field.
//
// Element e at chip offset (a, b, c) [m] (a along the scale, b across, c up), head at position s:
//   x = s + a cos(yaw) - b sin(yaw)
//   y = lateral_offset + a sin(yaw) + b cos(yaw)
//   z = d(s) + c + a tan(pitch_tilt) + b tan(roll_tilt),
//   d(s) = distance + runout_amplitude sin(2 pi s / runout_period + runout_phase).

#include <string>

#include "xmrsim/scale/field_source.h"

namespace xmr::scale {

struct ReadHeadOptions {
  double distance_m = 0.5e-3;       // sensing distance, chip centre above the scale [m]
  double lateral_offset_m = 0.0;    // across the scale [m]
  double yaw_rad = 0.0;             // rotation about z [rad]
  double pitch_tilt_rad = 0.0;      // tilt along the travel: distance varies across the chip [rad]
  double roll_tilt_rad = 0.0;       // tilt across the travel [rad]
  double runout_amplitude_m = 0.0;  // distance variation along the travel [m]
  double runout_period_m = 0.0;     // its period [m]; 0 = none
  double runout_phase_rad = 0.0;
  Points element_offsets_m = Points::Zero(3, 1);  // chip-frame positions of the elements [m]
  bool IsValid(std::string* why) const;
};

class ReadHead {
 public:
  explicit ReadHead(const ReadHeadOptions& options);  // throws on invalid options
  // Element positions (3 x elements) [m] with the head at position s [m].
  Points ElementPoints(double s_m) const;
  double DistanceAt(double s_m) const;
  const ReadHeadOptions& options() const { return o_; }

 private:
  ReadHeadOptions o_;
};

}  // namespace xmr::scale
