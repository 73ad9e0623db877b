#pragma once
// Physical and mathematical constants, SI, each with its unit. The one home of these numbers:
// every module takes them from here.

#include <numbers>

namespace xmr {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDegToRad = std::numbers::pi / 180.0;  // [rad/deg]
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;  // [deg/rad]
// Vacuum permeability, CODATA 2018 [T m/A].
inline constexpr double kMu0 = 1.25663706212e-6;
// Gyromagnetic ratio of the electron times mu0 [m/(A s)].
inline constexpr double kGamma0 = 2.211e5;
// 1 mT of mu0 H as a field strength H [A/m per mT].
inline constexpr double kAPerMPerMilliTesla = 1e-3 / kMu0;

}  // namespace xmr
