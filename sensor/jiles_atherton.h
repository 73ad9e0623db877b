#pragma once
// Jiles-Atherton hysteresis (Jiles & Atherton, J. Magn. Magn. Mater. 61, 48, 1986).
//
// Scalar 1986 form, He = H + alpha M, M_an = Ms L(He / a), L(x) = coth x - 1/x:
//   dM/dH = 1/(1+c) * delta_M (M_an - M) / (delta k - alpha (M_an - M)) + c/(1+c) dM_an/dHe
// delta = sign(dH/dt); delta_M = 1 when (M_an - M) has the sign of delta, else 0 (no negative
// slope after a reversal). Vector form for rotating fields (after Bergqvist 1996): the
// irreversible change is driven along D = M_an(He) - M by the field change along D,
//   dM/dt = 1/(1+c) * D max(0, D^ . dH/dt) / (k - alpha |D|) + c/(1+c) J_an dH/dt,
// J_an = dM_an/dHe; along a fixed axis it reduces exactly to the scalar form.
//
// Uniaxial anisotropy (ku > 0): the anhysteretic magnetization is the Boltzmann average of the
// moment direction over the sphere with the reduced energy -(He . m)/a - kappa (m . u)^2,
// kappa = Ku / (mu0 Ms a), the vector form of the anisotropic anhysteretic of Ramesh, Jiles and
// Roderick (IEEE Trans. Magn. 32, 4234, 1996; corrected by Szewczyk, Materials 7, 5109, 2014),
// which average the same energy over the plane of H and u. Ku = 0 gives Ms L(|He|/a) along He.
// J_an is then the moments' covariance, (Ms / a) (<m m^T> - <m><m>^T).

#include <Eigen/Core>
#include <string>

namespace xmr::sensor {

struct JilesAthertonParams {
  double ms_A_per_m = 1.6e6;   // saturation magnetization Ms [A/m]
  double a_A_per_m = 1100.0;   // anhysteretic shape a [A/m]
  double k_A_per_m = 400.0;    // pinning k [A/m]
  double c = 0.2;              // reversibility [1], 0 <= c < 1
  double alpha = 1.6e-3;       // interdomain coupling [1], >= 0, 3a > alpha Ms
  double ku_J_per_m3 = 0.0;    // uniaxial anisotropy energy density Ku [J/m^3], >= 0
  double easy_axis_deg = 0.0;  // its axis in the film plane, from the film's x axis [deg]
  bool IsValid(std::string* why) const;
  // Initial anhysteretic susceptibility Ms / (3a - alpha Ms) [1].
  double InitialAnhystereticSusceptibility() const {
    return ms_A_per_m / (3 * a_A_per_m - alpha * ms_A_per_m);
  }
};

// L(x) and L'(x), accurate near 0 (series) and for large |x|.
double Langevin(double x);
double LangevinDerivative(double x);

// The anhysteretic magnetization M_an(He) [A/m] and J_an = dM_an/dHe [1] (closed form for
// Ku = 0, else a Gauss-Legendre x trapezoid quadrature over the sphere, 96 x 64 nodes).
void Anhysteretic(const JilesAthertonParams& p, const Eigen::Vector3d& he, Eigen::Vector3d* man,
                  Eigen::Matrix3d* jan);

// Scalar slope dM/dH at (H, M) for a field moving in direction delta (+1 / -1).
double JilesAthertonSlope(const JilesAthertonParams& p, double h, double m, int delta);

// Vector rate dM/dt [A/(m s)] at (H, M) for the field rate dH/dt. Returns false when the model
// leaves its domain (k - alpha |D| <= 0), so that an integrator can retry with a smaller step.
bool JilesAthertonRate(const JilesAthertonParams& p, const Eigen::Vector3d& h,
                       const Eigen::Vector3d& m, const Eigen::Vector3d& dhdt,
                       Eigen::Vector3d* dmdt);

}  // namespace xmr::sensor
