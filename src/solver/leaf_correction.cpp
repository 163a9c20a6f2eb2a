#include "solver/leaf_correction.h"

#include <algorithm>
#include <array>
#include <vector>

#include "geometry/polygon.h"
#include "solver/element_fit.h"

namespace hrad {

namespace {

// A node is smooth for an emitter this many of its diameters away: the
// point kernel's curvature over it is then ~(1/8)(1/kSmoothDistance)^2 of
// its value, which a bilinear fit leaves out.
constexpr double kSmoothDistance = 2.0;

using element_fit::Frame;
using element_fit::FrameOf;

// The fit of `values` (at the fit points) at local coordinates (a, b).
double EvaluateFit(const std::array<float, 4>& values, bool quad, double a, double b) {
  const std::array<double, 4> w = element_fit::Weights(quad, a, b);
  double sum = 0.0;
  for (size_t k = 0; k < element_fit::PointCount(quad); ++k) sum += w[k] * static_cast<double>(values[k]);
  return sum;
}

class PolygonCorrector {
 public:
  PolygonCorrector(const Hierarchy& h, const TransferEvaluator& t, std::span<const Link> links,
                   const ElementArrivals& index, std::vector<std::array<float, 4>>& fit, std::vector<float>& coarse)
      : h_(h), t_(t), links_(links), index_(index), fit_(fit), coarse_(coarse) {}

  void Run(uint32_t polygon, std::span<float> correction) {
    quad_ = h_.scene().IsQuad(polygon);
    normal_ = glm::dvec3(h_.Normal(polygon));
    // Every inner element's arrivals descend its subtree.
    std::vector<uint32_t> stack{polygon};
    std::vector<uint32_t> elements;
    while (!stack.empty()) {
      const uint32_t e = stack.back();
      stack.pop_back();
      elements.push_back(e);
      fit_[e] = {0.f, 0.f, 0.f, 0.f};
      coarse_[e] = 0.f;
      const ElementNode& el = h_.element(e);
      if (el.first_child != kNoChild)
        for (uint32_t k = 0; k < 4; ++k) stack.push_back(el.first_child + k);
    }
    for (uint32_t a : elements) {
      const ElementNode& el = h_.element(a);
      if (el.first_child == kNoChild) continue;
      double sum = 0.0;
      for (uint32_t i = index_.first[a]; i < index_.first[a + 1]; ++i) {
        const uint32_t arrival = index_.arrivals[i];
        const Link& l = links_[arrival >> 1];
        sum += static_cast<double>(ArrivalCoefficient(h_, links_, arrival));
        const NodeId emitter = (arrival & 1u) ? l.a : l.b;
        for (uint32_t k = 0; k < 4; ++k) Descend(el.first_child + k, emitter, l.visibility);
      }
      coarse_[a] = static_cast<float>(sum);
    }
    // Top down: each leaf against its ancestors' fits and coefficients.
    struct Visit {
      uint32_t element;
      uint32_t depth;    // ancestors on the path
      double inherited;  // their coefficient sum
    };
    std::vector<uint32_t> path;
    std::vector<Visit> todo{{polygon, 0, 0.0}};
    while (!todo.empty()) {
      const Visit v = todo.back();
      todo.pop_back();
      path.resize(v.depth);
      const ElementNode& el = h_.element(v.element);
      if (el.first_child != kNoChild) {
        path.push_back(v.element);
        const double inherited = v.inherited + static_cast<double>(coarse_[v.element]);
        for (uint32_t k = 0; k < 4; ++k) todo.push_back({el.first_child + k, v.depth + 1, inherited});
        continue;
      }
      if (!(v.inherited > 0.0)) continue;
      // The leaf's centre in its polygon's parameters.
      const Frame f = FrameOf(el);
      const double c = quad_ ? 0.5 : 1.0 / 3.0;
      const double pu = f.u + f.step * c, pv = f.v + f.step * c;
      double own = static_cast<double>(fit_[v.element][0]);  // a leaf's own kernel sum
      for (uint32_t anc : path) {
        const Frame af = FrameOf(h_.element(anc));
        own += EvaluateFit(fit_[anc], quad_, (pu - af.u) / af.step, (pv - af.v) / af.step);
      }
      correction[v.element] = static_cast<float>(std::max(0.0, own) / v.inherited);
    }
  }

 private:
  void Descend(uint32_t e, NodeId emitter, float visibility) {
    const ElementNode& el = h_.element(e);
    if (el.first_child == kNoChild) {
      fit_[e][0] += visibility * t_.LeafUnoccluded(t_.PrepareLeaf(e), emitter);
      return;
    }
    std::array<glm::vec3, 4> corners;
    const int n = h_.Corners(e, corners);
    const std::span<const glm::vec3> c(corners.data(), static_cast<size_t>(n));
    const double diameter = transport::Diameter(c);
    if (t_.DistanceTo(glm::dvec3(geometry::Centroid(c)), emitter) > kSmoothDistance * diameter) {
      const Frame f = FrameOf(el);
      for (size_t k = 0; k < element_fit::PointCount(quad_); ++k) {
        const auto& p = element_fit::Point(quad_, k);
        const glm::dvec3 x(h_.PointOnPolygon(el.polygon, static_cast<float>(f.ParamU(p[0])),
                                             static_cast<float>(f.ParamV(p[1]))));
        fit_[e][k] += visibility * static_cast<float>(t_.PointKernel(x, normal_, emitter));
      }
      return;
    }
    for (uint32_t k = 0; k < 4; ++k) Descend(el.first_child + k, emitter, visibility);
  }

  const Hierarchy& h_;
  const TransferEvaluator& t_;
  std::span<const Link> links_;
  const ElementArrivals& index_;
  std::vector<std::array<float, 4>>& fit_;
  std::vector<float>& coarse_;
  bool quad_ = true;
  glm::dvec3 normal_{0.0};
};

}  // namespace

float ArrivalCoefficient(const Hierarchy& hierarchy, std::span<const Link> links, uint32_t arrival) {
  const Link& l = links[arrival >> 1];
  const float k = l.unoccluded * l.visibility;
  if ((arrival & 1u) == 0) return k;
  return ReverseCoefficient(hierarchy, k, l.a, l.b);
}

void ComputeLeafCorrections(const Hierarchy& hierarchy, const TransferEvaluator& transfer,
                            std::span<const Link> links, const ElementArrivals& index, ThreadPool& pool,
                            std::span<float> correction) {
  std::fill(correction.begin(), correction.end(), 1.f);
  // Scratch per element, written only by the task of its polygon.
  std::vector<std::array<float, 4>> fit(hierarchy.element_count());
  std::vector<float> coarse(hierarchy.element_count());
  const size_t polygons = hierarchy.scene().polygon_count();
  pool.ParallelFor(polygons, std::max<size_t>(1, polygons / 256), [&](size_t begin, size_t end) {
    PolygonCorrector corrector(hierarchy, transfer, links, index, fit, coarse);
    for (size_t p = begin; p < end; ++p)
      if (!hierarchy.IsLeaf(static_cast<uint32_t>(p))) corrector.Run(static_cast<uint32_t>(p), correction);
  });
}

}  // namespace hrad
