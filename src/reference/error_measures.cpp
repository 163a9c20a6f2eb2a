#include "reference/error_measures.h"

#include <algorithm>

#include <glm/common.hpp>
#include <glm/vec2.hpp>
#include <glm/exponential.hpp>
#include <glm/geometric.hpp>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

namespace hrad {

double Luminance(glm::dvec3 rgb) { return 0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z; }

ErrorReport MeasureError(std::span<const ComparedPoint> points, double dark_fraction, double max_relative_noise,
                         std::vector<PointError>* per_point) {
  ErrorReport r;
  double area = 0.0, mean_y = 0.0, reflected_y = 0.0, solution_y = 0.0;
  for (const ComparedPoint& p : points) {
    area += static_cast<double>(p.area);
    mean_y += static_cast<double>(p.area) * Luminance(glm::dvec3(p.reference));
    if (p.emitter) continue;
    reflected_y += static_cast<double>(p.area) * Luminance(glm::dvec3(p.reference));
    solution_y += static_cast<double>(p.area) * Luminance(glm::dvec3(p.solution));
  }
  if (!(area > 0.0)) return r;
  if (reflected_y > 0.0) r.power_error = solution_y / reflected_y - 1.0;
  mean_y /= area;
  const double dark = dark_fraction * mean_y;
  double w_sum = 0.0, sq = 0.0, noise = 0.0, mean = 0.0;
  glm::dvec3 sq_rgb(0.0), w_rgb(0.0);
  std::vector<std::pair<double, double>> by_error;  // |e|, area
  if (per_point) per_point->clear();
  for (size_t i = 0; i < points.size(); ++i) {
    const ComparedPoint& p = points[i];
    const double ref = Luminance(glm::dvec3(p.reference));
    if (!(ref > dark)) {
      ++r.dark_points;
      continue;
    }
    const double se = Luminance(glm::dvec3(p.standard_error)) / ref;
    if (se > max_relative_noise) {
      ++r.unresolved_points;
      continue;
    }
    const double w = static_cast<double>(p.area);
    const double e = Luminance(glm::dvec3(p.solution)) / ref - 1.0;
    w_sum += w, sq += w * e * e, mean += w * e;
    noise += w * se * se;
    for (int c = 0; c < 3; ++c) {
      const double rc = static_cast<double>(p.reference[c]);
      if (!(rc > dark)) continue;
      const double ec = static_cast<double>(p.solution[c]) / rc - 1.0;
      sq_rgb[c] += w * ec * ec, w_rgb[c] += w;
    }
    by_error.emplace_back(std::abs(e), w);
    if (per_point) per_point->push_back({i, e});
    r.max_error = std::max(r.max_error, std::abs(e));
    ++r.points;
  }
  if (!(w_sum > 0.0)) return r;
  r.rms_error = std::sqrt(sq / w_sum);
  r.mean_error = mean / w_sum;
  r.reference_noise = std::sqrt(noise / w_sum);
  for (int c = 0; c < 3; ++c) r.rms_error_rgb[c] = w_rgb[c] > 0.0 ? std::sqrt(sq_rgb[c] / w_rgb[c]) : 0.0;
  std::sort(by_error.begin(), by_error.end());
  double acc = 0.0;
  for (const auto& [e, w] : by_error) {
    acc += w;
    r.p95_error = e;
    if (acc >= 0.95 * w_sum) break;
  }
  r.below_noise = r.rms_error < 2.0 * r.reference_noise;
  return r;
}

ImageErrorReport MeasureImageError(std::span<const glm::vec3> solution, std::span<const glm::vec3> reference,
                                   std::span<const glm::vec3> variance, int width, int height) {
  ImageErrorReport r;
  auto lum = [](glm::vec3 v) { return Luminance(glm::dvec3(v)); };
  double brightest = 0.0, mean = 0.0;
  for (const glm::vec3& p : reference) brightest = std::max(brightest, lum(p)), mean += lum(p);
  mean /= static_cast<double>(std::max<size_t>(1, reference.size()));
  double sq = 0.0, sq_abs = 0.0, noise = 0.0, sum_s = 0.0, sum_r = 0.0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x);
      const double ref = lum(reference[i]);
      if (!(ref > 1e-3 * mean) || ref > 0.5 * brightest) continue;
      bool edge = false;
      for (int dy = -1; dy <= 1 && !edge; ++dy)
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int nx = std::clamp(x + dx, 0, width - 1), ny = std::clamp(y + dy, 0, height - 1);
          const double n = lum(reference[static_cast<size_t>(ny) * static_cast<size_t>(width) + static_cast<size_t>(nx)]);
          edge = !(n < 1.5 * ref && n > ref / 1.5);
        }
      if (edge) continue;
      const double sol = lum(solution[i]);
      const double e = sol / ref - 1.0;
      sq += e * e, sq_abs += (sol - ref) * (sol - ref);
      // Channels of one path are correlated: the sum of their errors bounds the luminance's.
      const glm::dvec3 v = glm::max(glm::dvec3(variance[i]), glm::dvec3(0.0));
      const double se = 0.2126 * std::sqrt(v.x) + 0.7152 * std::sqrt(v.y) + 0.0722 * std::sqrt(v.z);
      noise += (se / ref) * (se / ref);
      sum_s += sol, sum_r += ref;
      ++r.pixels;
    }
  if (r.pixels == 0) return r;
  const double n = static_cast<double>(r.pixels);
  r.relative_rmse = std::sqrt(sq / n);
  r.rmse = std::sqrt(sq_abs / n);
  r.noise = std::sqrt(noise / n);
  r.mean_ratio = sum_r > 0.0 ? sum_s / sum_r : 0.0;
  return r;
}

std::vector<ComparedPoint> GroupIntoPatches(std::span<const ComparedPoint> points, std::span<const uint32_t> polygon,
                                            std::span<const glm::vec3> position, std::span<const glm::vec3> normal,
                                            int cells) {
  // The points of each polygon, then each polygon's frame and extent.
  std::map<uint32_t, std::vector<size_t>> by_polygon;
  for (size_t i = 0; i < points.size(); ++i) by_polygon[polygon[i]].push_back(i);
  std::vector<ComparedPoint> patches;
  const int k = std::max(cells, 1);
  for (const auto& [poly, members] : by_polygon) {
    const glm::vec3 n = normal[members.front()];
    const glm::vec3 t = glm::normalize(std::abs(n.x) > 0.5f ? glm::cross(n, glm::vec3(0, 1, 0))
                                                            : glm::cross(n, glm::vec3(1, 0, 0)));
    const glm::vec3 b = glm::cross(n, t);
    glm::vec2 lo(INFINITY), hi(-INFINITY);
    std::vector<glm::vec2> uv(members.size());
    for (size_t m = 0; m < members.size(); ++m) {
      const glm::vec3 x = position[members[m]];
      uv[m] = {glm::dot(x, t), glm::dot(x, b)};
      lo = glm::min(lo, uv[m]);
      hi = glm::max(hi, uv[m]);
    }
    struct Sum {
      glm::dvec3 solution{0.0}, reference{0.0}, variance{0.0};
      double area = 0.0;
    };
    std::map<int, Sum> grid;
    for (size_t m = 0; m < members.size(); ++m) {
      auto cell = [&](int axis) {
        const float extent = hi[axis] - lo[axis];
        const int c = extent > 0.f ? static_cast<int>(static_cast<float>(k) * (uv[m][axis] - lo[axis]) / extent) : 0;
        return std::clamp(c, 0, k - 1);
      };
      const ComparedPoint& p = points[members[m]];
      Sum& s = grid[cell(0) * k + cell(1)];
      const double a = static_cast<double>(p.area);
      s.solution += a * glm::dvec3(p.solution);
      s.reference += a * glm::dvec3(p.reference);
      s.variance += a * a * glm::dvec3(p.standard_error) * glm::dvec3(p.standard_error);
      s.area += a;
    }
    for (const auto& [cell, s] : grid) {
      if (!(s.area > 0.0)) continue;
      patches.push_back({glm::vec3(s.solution / s.area), glm::vec3(s.reference / s.area),
                         glm::vec3(glm::sqrt(s.variance) / s.area), static_cast<float>(s.area),
                         points[members.front()].emitter});
    }
  }
  return patches;
}

}  // namespace hrad
