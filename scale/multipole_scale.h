#pragma once
// Infinitely wide (2D) multipole scale: poles of length p magnetized alternately +-M along z,
// M = Br / mu0, in a layer -t <= z <= 0, optionally on an ideal soft-iron backing at z = -t.
//
// Closed-form Fourier series (pole centred at x = x0 magnetized +z, k_n = n pi / p, n odd):
//   B_n(z) = (2 Br / (n pi)) (1 - e^{-k_n t}) e^{-k_n z} tau_n,  tau_n = sinc(k_n w / 2)
//   Bz + i Bx = sum_n (-1)^((n-1)/2) B_n(z) e^{i k_n (x - x0)}
// With the backing (method of images: the top face's image at z = -2t, the bottom face's charge
// cancels) the thickness factor becomes 1 - e^{-2 k_n t}. w is the width of a linear transition
// between poles (0 = a square wave). Each term is the field of the surface charges +-M cos(k x)
// on the layer's faces; see docs/scale.md.

#include <complex>
#include <cstdint>
#include <string>
#include <vector>

#include "xmrsim/scale/field_source.h"

namespace xmr::scale {

struct MultipoleScaleOptions {
  double pole_length_m = 2e-3;       // p: length of one pole [m]
  double thickness_m = 1e-3;         // t: magnet thickness [m]
  double remanence_T = 0.25;         // Br [T]
  bool soft_iron_backing = false;    // ideal (mu -> infinity) backing under the magnet
  double transition_width_m = 0.0;   // w: linear transition between poles [m], 0 = square wave
  double first_pole_centre_m = 0.0;  // x0: centre of a +z pole [m]
  double series_tolerance = 1e-10;   // truncate the series when its tail is below this share of B_1
  int max_harmonics = 20001;         // cap on n (odd), for points very close to the surface
  bool IsValid(std::string* why) const;
};

class MultipoleSeries final : public FieldSource {
 public:
  explicit MultipoleSeries(const MultipoleScaleOptions& options);  // throws on invalid options
  void Field(const Eigen::Ref<const Points>& r, Eigen::Ref<Points> h) const override;
  // Amplitude of harmonic n (odd) of B at height z [T].
  double HarmonicAmplitude_T(int n, double z_m) const;
  // Highest odd harmonic used at height z.
  int HarmonicsFor(double z_m) const;
  const MultipoleScaleOptions& options() const { return o_; }

 private:
  MultipoleScaleOptions o_;
};

// Pole layout of a finite scale: boundaries b_0 < b_1 < ... < b_P [m] and one relative
// magnetization per pole (pole j spans [b_j, b_{j+1}], sign (-1)^j times m_j, m_j ~ 1).
struct PoleLayout {
  std::vector<double> boundaries_m;
  std::vector<double> magnetization;  // relative, signed: +1, -1, +1, ... for an ideal scale
  int num_poles() const { return static_cast<int>(magnetization.size()); }
};

struct ScaleImperfections {
  double pitch_sigma_m = 0.0;           // random pole-boundary displacement, std [m]
  std::vector<double> pitch_profile_m;  // given boundary displacements [m] (added; size P+1 or 0)
  double magnetization_sigma = 0.0;     // relative std of each pole's magnetization [1]
  uint64_t seed = 1;
};

// num_poles poles centred on x = 0 (an odd count puts a +z pole's centre at 0).
PoleLayout MakePoleLayout(const MultipoleScaleOptions& options, int num_poles,
                          const ScaleImperfections& imperfections = {});

// The scale as surface-charge strips along x: each constant-magnetization piece puts sigma = M
// on the top face (z0 = 0) and -sigma on the bottom face (z0 = -t), or with the backing its
// image -sigma at z0 = -2t. Transitions are resolved into `substrips` steps.
struct ChargeStrip {
  double x1, x2, z0, sigma;  // [m], [m], [m], surface charge [A/m]
};
std::vector<ChargeStrip> ChargeStrips(const MultipoleScaleOptions& options,
                                      const PoleLayout& layout, int substrips);

// The same 2D scale by direct superposition of uniformly charged strips (closed form), for any
// layout: finite, with pitch errors and magnetization variation. Transitions of width w are
// resolved into `transition_substrips` steps.
class StripScale final : public FieldSource {
 public:
  StripScale(const MultipoleScaleOptions& options, PoleLayout layout,
             int transition_substrips = 32);
  void Field(const Eigen::Ref<const Points>& r, Eigen::Ref<Points> h) const override;

 private:
  std::vector<ChargeStrip> strips_;
};

}  // namespace xmr::scale
