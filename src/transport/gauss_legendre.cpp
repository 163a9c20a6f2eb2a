#include "transport/gauss_legendre.h"

#include <cmath>
#include <numbers>

#include "util/check.h"

namespace hrad::transport {

// By Newton iteration on the Legendre polynomial from the Chebyshev guess.
const GaussRule& Gauss(int order) {
  static const std::array<GaussRule, kMaxGaussOrder + 1> rules = [] {
    std::array<GaussRule, kMaxGaussOrder + 1> r{};
    for (int m = 1; m <= kMaxGaussOrder; ++m) {
      const double md = m;
      for (int i = 0; i < m; ++i) {
        double z = std::cos(std::numbers::pi * (i + 0.75) / (md + 0.5));
        double dp = 1.0;
        for (int iter = 0; iter < 100; ++iter) {
          // P_m(z) and P_m'(z) by the three-term recurrence.
          double p0 = 1.0, p1 = z;
          for (int k = 2; k <= m; ++k) {
            double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
            p0 = p1;
            p1 = p2;
          }
          dp = md * (z * p1 - p0) / (z * z - 1.0);
          double dz = p1 / dp;
          z -= dz;
          if (std::abs(dz) < 1e-16) break;
        }
        r[m].t[i] = 0.5 * (1.0 - z);
        r[m].w[i] = 1.0 / ((1.0 - z * z) * dp * dp);  // = (2 / ((1-z^2) P'^2)) / 2
      }
    }
    return r;
  }();
  HRAD_CHECK(order >= 1 && order <= kMaxGaussOrder);
  return rules[static_cast<size_t>(order)];
}

}  // namespace hrad::transport
