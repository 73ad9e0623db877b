#include "xmrsim/compensator/angle.h"

namespace xmr::compensator {

std::vector<double> Unwrap(std::span<const double> v, double period) {
  std::vector<double> out(v.begin(), v.end());
  if (!(period > 0.0)) return out;
  for (size_t k = 1; k < v.size(); ++k)
    out[k] = out[k - 1] + WrapSymmetric(v[k] - v[k - 1], period);
  return out;
}

}  // namespace xmr::compensator
