// A bilinear (quads) or linear (triangles) fit of a function over one
// element of the hierarchy, from its values at the element's fit points:
// the 2 x 2 Gauss points of a quad's parameter square, the 3-point rule of
// a triangle. Used where a link's point kernel is smooth over a node (the
// leaf correction, the near field), so that the leaves below read it
// without evaluating the kernel.
#pragma once

#include <array>
#include <cstddef>

#include "hierarchy/hierarchy.h"

namespace hrad::element_fit {

constexpr double kG0 = 0.21132486540518713, kG1 = 0.78867513459481287;
constexpr std::array<std::array<double, 2>, 4> kQuadPoints = {{{kG0, kG0}, {kG1, kG0}, {kG0, kG1}, {kG1, kG1}}};
constexpr std::array<std::array<double, 2>, 3> kTrianglePoints = {
    {{1.0 / 6, 1.0 / 6}, {2.0 / 3, 1.0 / 6}, {1.0 / 6, 2.0 / 3}}};

inline size_t PointCount(bool quad) { return quad ? 4 : 3; }
inline const std::array<double, 2>& Point(bool quad, size_t k) { return quad ? kQuadPoints[k] : kTrianglePoints[k]; }

// An element's local coordinates (alpha, beta): its polygon parameters are
// (u, v) + step (alpha, beta), step = sigma s, sigma = -1 for a flipped triangle.
struct Frame {
  double u, v, step;
  double ParamU(double alpha) const { return u + step * alpha; }
  double ParamV(double beta) const { return v + step * beta; }
};

inline Frame FrameOf(const ElementNode& e) {
  const double sigma = (e.flags & ElementNode::kFlipped) ? -1.0 : 1.0;
  return {static_cast<double>(e.u), static_cast<double>(e.v), sigma * static_cast<double>(e.s)};
}

// The weights of the fit points' values at local coordinates (a, b) (the
// fourth is 0 on a triangle).
inline std::array<double, 4> Weights(bool quad, double a, double b) {
  if (quad) {
    const double la1 = (a - kG0) / (kG1 - kG0), lb1 = (b - kG0) / (kG1 - kG0);
    const double la0 = 1.0 - la1, lb0 = 1.0 - lb1;
    return {la0 * lb0, la1 * lb0, la0 * lb1, la1 * lb1};
  }
  const double wa = (a - 1.0 / 6) * 2.0, wb = (b - 1.0 / 6) * 2.0;
  return {1.0 - wa - wb, wa, wb, 0.0};
}

}  // namespace hrad::element_fit
