// Gauss-Legendre rules on [0, 1], for the form factors' quadratures.
#pragma once

#include <array>

namespace hrad::transport {

inline constexpr int kMaxGaussOrder = 16;

// Nodes t[i] in (0, 1) and weights w[i] (summing to 1) of the order-point
// rule, i < order; exact for polynomials of degree 2 order - 1.
struct GaussRule {
  std::array<double, kMaxGaussOrder> t{}, w{};
};

// REQUIRES: 1 <= order <= kMaxGaussOrder. Thread-safe (built once).
const GaussRule& Gauss(int order);

}  // namespace hrad::transport
