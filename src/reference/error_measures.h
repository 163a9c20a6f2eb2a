// Error of a solution against a reference at the reference's points.
//
// Relative errors e_i = B_i / R_i - 1 (luminance Y = 0.2126 R + 0.7152 G +
// 0.0722 B, and per channel), weighted by each point's area. Two kinds of
// points have no meaningful relative error and are counted apart: dark ones,
// whose reference luminance is below `dark_fraction` of the area-weighted
// mean (under a box), and unresolved ones, whose reference's relative
// standard error exceeds `max_relative_noise` (a dim corner reached by a
// few lucky paths: one such point at 256 paths gave an error of 192). The reference's own noise is the
// area-weighted RMS of its relative standard error: an rms_error that is not
// clearly above it measures the reference, not the solution
// (`below_noise`).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

namespace hrad {

struct ErrorReport {
  double rms_error = 0.0;            // luminance, area-weighted RMS of e_i
  glm::dvec3 rms_error_rgb{0.0};     // per channel
  double p95_error = 0.0;            // 95th percentile of |e_i| by area
  double max_error = 0.0;            // largest |e_i|
  double mean_error = 0.0;           // area-weighted mean of e_i (bias: + too bright)
  // sum of A_i Y(B_i) over sum of A_i Y(R_i), minus 1, over every point
  // but the lamps', dark and unresolved ones too: the bias in the
  // reflected light as a whole. Unlike
  // mean_error it needs no point left out, and leaving points out by the
  // reference's own noise keeps those where its paths happened to come out
  // bright (se_i / R_i is smaller where R_i is): MH against a 256-path
  // reference, 24% of its points unresolved, mean_error -7.8%, against a
  // 1,024-path one +0.1% (doc/accuracy.md).
  double power_error = 0.0;
  double reference_noise = 0.0;      // area-weighted RMS of se_i / R_i (luminance)
  bool below_noise = false;          // rms_error < 2 x reference_noise
  size_t points = 0;                 // compared
  size_t dark_points = 0;            // left out as dark
  size_t unresolved_points = 0;      // left out as too noisy in the reference
};

struct ComparedPoint {
  glm::vec3 solution;    // W/m^2
  glm::vec3 reference;   // W/m^2
  glm::vec3 standard_error;
  float area;
  bool emitter = false;  // on a lamp: out of power_error (its own emission would dilute the reflected light's)
};

double Luminance(glm::dvec3 rgb);

// A solution's image against a reference image and the variance of its
// pixels (hrad reference --image). Compared: pixels lit in the reference,
// below half the brightest (emitters), and not at a silhouette or shadow
// edge (the reference's 3 x 3 neighbourhood within a factor 1.5), where
// sub-pixel sampling differs between the renders.
struct ImageErrorReport {
  double relative_rmse = 0.0;  // RMS over pixels of L_solution / L_reference - 1 (luminance)
  double rmse = 0.0;           // RMS of the luminance difference, W/m^2/sr
  double noise = 0.0;          // RMS over pixels of the reference's relative standard error
  double mean_ratio = 0.0;     // sum of solution / sum of reference luminance
  size_t pixels = 0;
};
// REQUIRES: the three spans have width * height entries.
ImageErrorReport MeasureImageError(std::span<const glm::vec3> solution, std::span<const glm::vec3> reference,
                                   std::span<const glm::vec3> variance, int width, int height);

// One compared point's relative error (luminance), by its index in the
// points given to MeasureError.
struct PointError {
  size_t index;
  double error;  // B / R - 1
};

// Per patch: the points of each polygon (polygon[i], at position[i] with
// front normal normal[i]) grouped in a cells x cells grid over their
// extent in the polygon's plane, each cell one point: the area-weighted
// means of solution and reference, the standard error of that mean, the
// area summed. The peer of issue 16 is scored per patch; a point measure
// also counts what varies inside a patch. Cells in no set order.
// REQUIRES: the spans have points.size() entries; cells >= 1.
std::vector<ComparedPoint> GroupIntoPatches(std::span<const ComparedPoint> points, std::span<const uint32_t> polygon,
                                            std::span<const glm::vec3> position, std::span<const glm::vec3> normal,
                                            int cells);

// `per_point`, when given, receives the error of every compared point (not
// the dark or unresolved ones), in the order of `points`.
ErrorReport MeasureError(std::span<const ComparedPoint> points, double dark_fraction = 1e-3,
                         double max_relative_noise = 0.25, std::vector<PointError>* per_point = nullptr);

}  // namespace hrad
