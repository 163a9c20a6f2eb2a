// hrad compare: a lit scene (written by hrad solve -o) against a reference
// (hrad reference): the solution's per-vertex radiosity interpolated at each
// reference point, and the error measures of src/reference/error_measures.h.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include <optional>

#include "commands.h"
#include "geometry/polygon.h"
#include "hrad/scene_io.h"
#include "reference/error_measures.h"
#include "reference/reference_file.h"
#include "render/image.h"
#include "render/lit_shader.h"
#include "visibility/visibility.h"

namespace hrad::cli {

namespace {

struct CompareArgs {
  std::string lit, reference;
  std::optional<std::string> image, reference_image;
  bool json = false;
  size_t worst = 0;  // list this many points, largest share of the squared error first
  int patches = 0;   // also per patch: each polygon's points averaged in a patches x patches grid
};

// A point of the --worst list.
struct WorstPoint {
  size_t sample;      // in the reference
  double error;       // B / R - 1
  double share;       // of the area-weighted squared error
  glm::vec3 solution, reference;
};

// The `count` compared points that carry most of the squared error.
std::vector<WorstPoint> WorstPoints(std::span<const ComparedPoint> points, std::span<const size_t> sample_of,
                                    std::span<const PointError> errors, size_t count) {
  double total = 0.0;
  for (const PointError& e : errors) total += static_cast<double>(points[e.index].area) * e.error * e.error;
  std::vector<WorstPoint> out;
  for (const PointError& e : errors) {
    const ComparedPoint& p = points[e.index];
    const double share = total > 0.0 ? static_cast<double>(p.area) * e.error * e.error / total : 0.0;
    out.push_back({sample_of[e.index], e.error, share, p.solution, p.reference});
  }
  const size_t n = std::min(count, out.size());
  std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n), out.end(),
                    [](const WorstPoint& a, const WorstPoint& b) { return a.share > b.share; });
  out.resize(n);
  return out;
}

// The image comparison, or why it cannot be made.
Expected<ImageErrorReport> CompareImages(const std::string& image, const std::string& reference) {
  auto sol = ReadPfm(image);
  if (!sol.ok()) return sol.status();
  auto ref = ReadPfm(reference);
  if (!ref.ok()) return ref.status();
  const std::string var_path = ReferenceVariancePath(reference);
  auto var = ReadPfm(var_path);
  if (!var.ok()) return var.status();
  if (sol->width != ref->width || sol->height != ref->height || var->width != ref->width || var->height != ref->height)
    return Status::InvalidInput(image + ": " + std::to_string(sol->width) + "x" + std::to_string(sol->height) +
                                " pixels, but " + reference + " has " + std::to_string(ref->width) + "x" +
                                std::to_string(ref->height) + " (and its variance " + std::to_string(var->width) +
                                "x" + std::to_string(var->height) + ")");
  return MeasureImageError(sol->pixels, ref->pixels, var->pixels, ref->width, ref->height);
}

glm::vec3 PolygonNormal(const Scene& s, uint32_t poly) {
  const auto c = s.Corners(poly);
  return geometry::Normal(std::span<const glm::vec3>(c.data(), static_cast<size_t>(s.VertexCount(poly))));
}

int RunCompare(const CompareArgs& args, const GlobalOptions& global) {
  std::vector<glm::vec3> radiosity;
  LoadOptions options;
  options.merge_quads = false;  // triangles as written, for barycentric interpolation
  options.vertex_radiosity = &radiosity;
  LoadReport report;
  Expected<Scene> lit = LoadScene(args.lit, options, &report);
  if (!lit.ok()) return ReportError(lit.status());
  Expected<ReferenceSet> ref = LoadReference(args.reference);
  if (!ref.ok()) return ReportError(ref.status());
  VisibilityOptions by_side;
  by_side.hits_by_side = true;  // of a two-sided surface's twins, the one facing the point's way
  auto visibility = Visibility::Build(*lit, by_side);
  if (!visibility.ok()) return ReportError(visibility.status());
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& p : lit->positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  // A millimetre in a 50 m hall: below the thinnest objects, above float precision.
  const float delta = 2e-5f * glm::length(hi - lo);
  // Each reference point onto the lit surface: along its normal, from just
  // in front onto a polygon's front, then from just behind onto its back,
  // so that of two back-to-back coincident polygons (a two-sided surface)
  // it is always the one facing the point's way.
  std::vector<Ray> rays;
  for (const ReferenceSample& s : ref->samples) {
    rays.push_back({s.at.point + delta * s.normal, -s.normal, 2.f * delta, Ray::Side::kFront});
    rays.push_back({s.at.point - delta * s.normal, s.normal, 2.f * delta, Ray::Side::kBack});
  }
  std::vector<Hit> hits(rays.size());
  (*visibility)->Intersect(rays, hits);
  std::vector<ComparedPoint> points;
  std::vector<size_t> sample_of;  // the reference sample of each compared point
  size_t missed = 0;
  for (size_t i = 0; i < ref->samples.size(); ++i) {
    const ReferenceSample& s = ref->samples[i];
    // On a lit polygon facing the same way (a coincident plane of another
    // scene does not count), from the front, else from behind: near a thin
    // object the front ray may meet the other side's face first.
    auto on_lit = [&](const Hit& x) {
      return x.hit() && glm::dot(PolygonNormal(*lit, x.polygon), s.normal) > 0.99f;
    };
    const Hit& h = on_lit(hits[2 * i]) ? hits[2 * i] : hits[2 * i + 1];
    if (!on_lit(h)) {
      ++missed;
      continue;
    }
    points.push_back({InterpolateVertexRadiosity(*lit, radiosity, h.polygon, s.at.point), ref->estimates[i].mean,
                      ref->estimates[i].standard_error, s.area, lit->MaterialOf(h.polygon).IsEmitter()});
    sample_of.push_back(i);
  }
  if (missed > ref->samples.size() / 100)
    return ReportError(Status::InvalidInput(args.lit + ": " + std::to_string(missed) + " of the " +
                                            std::to_string(ref->samples.size()) + " points of " + args.reference +
                                            " do not lie on it (a different scene?)"));
  std::vector<PointError> errors;
  const ErrorReport e = MeasureError(points, 1e-3, 0.25, args.worst > 0 ? &errors : nullptr);
  std::optional<ErrorReport> per_patch;
  size_t patches = 0;
  if (args.patches > 0) {
    std::vector<uint32_t> polygon;
    std::vector<glm::vec3> position, normal;
    for (size_t i : sample_of) {
      polygon.push_back(ref->samples[i].at.polygon);
      position.push_back(ref->samples[i].at.point);
      normal.push_back(ref->samples[i].normal);
    }
    const std::vector<ComparedPoint> cells = GroupIntoPatches(points, polygon, position, normal, args.patches);
    patches = cells.size();
    per_patch = MeasureError(cells);
  }
  const std::vector<WorstPoint> worst = WorstPoints(points, sample_of, errors, args.worst);
  std::optional<ImageErrorReport> img;
  if (args.image) {
    auto measured = CompareImages(*args.image, *args.reference_image);
    if (!measured.ok()) return ReportError(measured.status());
    img = *measured;
  }
  if (args.json) {
    nlohmann::ordered_json j;
    j["lit"] = args.lit;
    j["reference"] = args.reference;
    j["rms_error"] = e.rms_error;
    j["rms_error_rgb"] = {e.rms_error_rgb.x, e.rms_error_rgb.y, e.rms_error_rgb.z};
    j["p95_error"] = e.p95_error;
    j["max_error"] = e.max_error;
    j["mean_error"] = e.mean_error;
    j["power_error"] = e.power_error;
    j["reference_noise"] = e.reference_noise;
    j["below_noise"] = e.below_noise;
    j["points"] = e.points;
    j["dark_points"] = e.dark_points;
    j["unresolved_points"] = e.unresolved_points;
    j["missed_points"] = missed;
    if (per_patch) {
      j["patch_cells"] = args.patches;
      j["patches"] = patches;
      j["patch_rms_error"] = per_patch->rms_error;
      j["patch_p95_error"] = per_patch->p95_error;
      j["patch_mean_error"] = per_patch->mean_error;
      j["patch_power_error"] = per_patch->power_error;
      j["patch_reference_noise"] = per_patch->reference_noise;
    }
    if (args.worst > 0) {
      nlohmann::ordered_json list = nlohmann::ordered_json::array();
      for (const WorstPoint& w : worst) {
        const ReferenceSample& rs = ref->samples[w.sample];
        list.push_back({{"point", {rs.at.point.x, rs.at.point.y, rs.at.point.z}},
                        {"normal", {rs.normal.x, rs.normal.y, rs.normal.z}},
                        {"polygon", rs.at.polygon},
                        {"error", w.error},
                        {"share", w.share},
                        {"solution", {w.solution.x, w.solution.y, w.solution.z}},
                        {"reference", {w.reference.x, w.reference.y, w.reference.z}}});
      }
      j["worst"] = list;
    }
    if (img) {
      j["image_relative_rmse"] = img->relative_rmse;
      j["image_rmse"] = img->rmse;
      j["image_noise"] = img->noise;
      j["image_mean_ratio"] = img->mean_ratio;
      j["image_pixels"] = img->pixels;
    }
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("rms_error        %.4f (luminance; R %.4f G %.4f B %.4f)\n", e.rms_error, e.rms_error_rgb.x,
                e.rms_error_rgb.y, e.rms_error_rgb.z);
    std::printf("p95_error        %.4f\nmax_error        %.4f\nmean_error       %+.4f\n", e.p95_error, e.max_error,
                e.mean_error);
    std::printf("power_error      %+.4f (the reflected light over every point but the lamps', against the reference's)\n", e.power_error);
    std::printf("reference_noise  %.4f%s\n", e.reference_noise,
                e.below_noise ? "  (rms_error is within 2x the reference's noise: not resolved)" : "");
    std::printf("points           %zu compared, %zu dark, %zu unresolved in the reference, %zu not on the lit scene\n",
                e.points, e.dark_points, e.unresolved_points, missed);
    if (per_patch)
      std::printf("per patch        rms_error %.4f, p95_error %.4f, mean_error %+.4f, reference noise %.4f (%zu patches: "
                  "the points of each polygon averaged in a %d x %d grid)\n",
                  per_patch->rms_error, per_patch->p95_error, per_patch->mean_error, per_patch->reference_noise, patches,
                  args.patches, args.patches);
    if (img)
      std::printf("image            relative RMSE %.4f (RMSE %.4g W/m^2/sr), reference noise %.4f, mean ratio %.4f, "
                  "%zu pixels\n",
                  img->relative_rmse, img->rmse, img->noise, img->mean_ratio, img->pixels);
    if (!worst.empty())
      std::printf("worst points (share of the squared error; reference polygon, point, normal; solution / reference "
                  "luminance):\n");
    for (const WorstPoint& w : worst) {
      const ReferenceSample& rs = ref->samples[w.sample];
      const glm::dvec3 at(rs.at.point), n(rs.normal);
      std::printf("  %5.1f%%  error %+9.3f  polygon %u  at (%.3f, %.3f, %.3f)  normal (%.2f, %.2f, %.2f)  %.4g / %.4g\n",
                  100.0 * w.share, w.error, rs.at.polygon, at.x, at.y, at.z, n.x, n.y, n.z, Luminance(glm::dvec3(w.solution)), Luminance(glm::dvec3(w.reference)));
    }
  }
  (void)global;
  return kExitOk;
}

}  // namespace

void AddCompareCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* sub = app.add_subcommand("compare", "error of a lit scene against a reference");
  sub->add_option("lit", args->lit, "lit scene written by hrad solve -o (.glb or .gltf)")->required();
  sub->add_option("reference", args->reference, "reference written by hrad reference (.json)")->required();
  sub->add_flag("--json", args->json, "print JSON");
  sub->add_option("--patches", args->patches,
                  "also score per patch: each polygon's points averaged in an N x N grid over it (as a peer scored "
                  "per patch is), beside the per-point figures")
      ->check(CLI::Range(1, 1024));
  sub->add_option("--worst", args->worst,
                  "list the N compared points that carry most of the squared error (where the solution is wrong)");
  auto* image = sub->add_option("--image", args->image, "the solution's linear render (.pfm, hrad solve --image)");
  auto* ref_image = sub->add_option("--reference-image", args->reference_image,
                                    "the reference's image (.pfm, hrad reference --image; its .var.pfm beside it)");
  image->needs(ref_image);
  ref_image->needs(image);
  commands.push_back({sub, [args, &global] { return RunCompare(*args, global); }});
}

}  // namespace hrad::cli
