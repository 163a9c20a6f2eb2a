// Closed-form form factors from Howell's catalogue, for the form-factor tests.
#pragma once

#include <cmath>
#include <numbers>

namespace hrad::transport {

// Howell C-11: directly opposed parallel a x b rectangles at distance c.
inline double HowellParallel(double a, double b, double c) {
  const double x = a / c, y = b / c;
  const double x1 = std::sqrt(1 + x * x), y1 = std::sqrt(1 + y * y);
  return 2.0 / (std::numbers::pi * x * y) *
         (std::log(x1 * y1 / std::sqrt(1 + x * x + y * y)) + x * y1 * std::atan(x / y1) +
          y * x1 * std::atan(y / x1) - x * std::atan(x) - y * std::atan(y));
}

// Howell C-14: from an l x w rectangle to a perpendicular l x h rectangle
// sharing the edge of length l.
inline double HowellPerpendicular(double l, double w, double h) {
  const double W = w / l, H = h / l, W2 = W * W, H2 = H * H, S = std::sqrt(W2 + H2);
  const double log_term = std::log((1 + W2) * (1 + H2) / (1 + W2 + H2)) +
                          W2 * std::log(W2 * (1 + W2 + H2) / ((1 + W2) * (W2 + H2))) +
                          H2 * std::log(H2 * (1 + H2 + W2) / ((1 + H2) * (H2 + W2)));
  return 1.0 / (std::numbers::pi * W) * (W * std::atan(1 / W) + H * std::atan(1 / H) - S * std::atan(1 / S) + 0.25 * log_term);
}

}  // namespace hrad::transport
