// The solver's transport of its own solution against the exact gather of
// it: per leaf, the irradiance the solve gave it (LeafPatch::irradiance)
// against the mean radiosity seen along cosine-distributed rays from its
// points (the first front each ray hits, 0 for a back or nothing), the
// one-bounce integral of the solved radiosity. In a scene whose radiosity
// the solve got right both agree, and where the solve's links lose light
// the first is the lower: the sums over leaves (area-weighted) say how much
// each bounce loses, and by which receivers. Diagnostic of issue 15 (the
// halls absorb less than their lamps emit). The emitters' part of the
// exact gather is drawn on the lamps (by power, a shadow ray each), the
// rest by the cosine rays: on a small lamp the cosine rays alone left the
// sum's noise at a few percent. Not Google Benchmark.
//   gather_check SCENE [shoot|hrc] [budget MiB] [rays per leaf]
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <glm/geometric.hpp>

#include "bench/diagnostic_scene.h"
#include "hrad/solver.h"
#include "util/parallel.h"
#include "util/random.h"
#include "visibility/visibility.h"

namespace {

using namespace hrad;

// Area-weighted sums of one group of leaves (green channel).
struct Sums {
  double area = 0.0, solver = 0.0, exact = 0.0, exact_direct = 0.0;
  void Add(double a, double h_solver, double h_exact, double h_direct) {
    area += a, solver += a * h_solver, exact += a * h_exact, exact_direct += a * h_direct;
  }
  void Print(const char* name, double total_exact) const {
    if (area <= 0.0) return;
    std::printf("  %-28s %5.1f%% of the area, %5.1f%% of the exact light: solver/exact %.4f (indirect %.4f), lost %+.4f of all\n",
                name, 100.0 * area / std::max(1e-30, 0.0 + area_all), 100.0 * exact / total_exact,
                solver / std::max(1e-30, exact), (solver - exact_direct) / std::max(1e-30, exact - exact_direct),
                (solver - exact) / total_exact);
  }
  static inline double area_all = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: gather_check SCENE [shoot|hrc] [budget MiB] [rays per leaf]\n");
    return 2;
  }
  auto loaded = LoadDiagnosticScene(argv[1]);
  if (!loaded) return 1;
  SolverOptions options = DiagnosticOptions(argc, argv);
  const int rays_per_leaf = argc > 4 ? std::max(1, std::atoi(argv[4])) : 16;
  if (const char* e = std::getenv("HRAD_EPSILON")) options.epsilon = std::atof(e);
  if (const char* v = std::getenv("HRAD_VISIBILITY_SAMPLES")) options.visibility_samples = std::atoi(v);
  SolveStats stats;
  auto solved = Solve(loaded->scene, options, &stats);
  if (!solved.ok()) {
    std::fprintf(stderr, "%s\n", solved.status().message().c_str());
    return 1;
  }
  const Scene& scene = loaded->scene;
  const Solution& solution = **solved;
  std::vector<glm::vec3> normals(scene.polygon_count());
  std::vector<float> polygon_area(scene.polygon_count());
  for (size_t p = 0; p < scene.polygon_count(); ++p) {
    const glm::vec3 n = AreaNormal(scene, p);
    normals[p] = glm::normalize(n);
    polygon_area[p] = 0.5f * glm::length(n);
  }
  const float lift = loaded->visibility->offset();
  // The lamps, to draw the direct light on: cumulative power (green).
  std::vector<uint32_t> lamps;
  std::vector<double> lamp_cdf;
  double lamp_power = 0.0;
  for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
    const double e = static_cast<double>(scene.MaterialOf(p).emission.y);
    if (e <= 0.0) continue;
    lamp_power += e * static_cast<double>(polygon_area[p]);
    lamps.push_back(p), lamp_cdf.push_back(lamp_power);
  }
  Sums all;
  std::array<Sums, 3> facing;  // up, down, sideways
  std::array<Sums, 4> by_polygon_area;  // < 0.01, < 0.1, < 1, >= 1 m^2
  std::array<Sums, 4> by_leaf_share;    // leaf area / polygon area: 1, >= 1/16, >= 1/256, less
  std::vector<LeafPatch> leaves;
  solution.ForEachLeaf([&](const LeafPatch& leaf) { leaves.push_back(leaf); });
  // Per leaf, the exact gather of the solved radiosity (all of it, and the
  // emitters' part), in parallel.
  std::vector<std::pair<double, double>> gathered(leaves.size());
  ThreadPool pool;
  pool.ParallelFor(leaves.size(), 256, [&](size_t begin, size_t end) {
    std::vector<Ray> rays;
    std::vector<Hit> hits;
    std::vector<Segment> segments;
    std::vector<double> weights;
    std::vector<uint8_t> visible;
    for (size_t l = begin; l < end; ++l) {
      const LeafPatch& leaf = leaves[l];
      const glm::vec3 n = normals[leaf.polygon];
      Rng rng(0xC0FFEE, l);
      rays.clear();
      for (int i = 0; i < rays_per_leaf; ++i) {
        const float u = rng.Uniform(), v = rng.Uniform();
        const glm::vec3 x = PointOnCorners(leaf.corners, u, v);
        const float r1 = rng.Uniform(), r2 = rng.Uniform();
        rays.push_back({x + lift * n, CosineDirection(n, r1, r2)});
      }
      hits.assign(rays.size(), Hit{});
      loaded->visibility->IntersectSerial(rays, hits);
      double seen = 0.0;  // reflected light only: the emitters' is drawn below
      for (size_t i = 0; i < rays.size(); ++i) {
        const Hit& h = hits[i];
        if (!h.hit() || glm::dot(normals[h.polygon], rays[i].direction) > 0.f) continue;
        const glm::vec3 y = rays[i].origin + h.t * rays[i].direction;
        seen += static_cast<double>(solution.RadiosityAtPoint(h.polygon, y).y - scene.MaterialOf(h.polygon).emission.y);
      }
      // Direct light: a lamp by power, a point on it, a shadow ray.
      segments.clear(), weights.clear();
      for (int i = 0; i < rays_per_leaf && !lamps.empty(); ++i) {
        const glm::vec3 x = rays[static_cast<size_t>(i)].origin - lift * n;
        const double pick = rng.UniformDouble() * lamp_power;
        const size_t j = std::min<size_t>(lamps.size() - 1, static_cast<size_t>(std::upper_bound(lamp_cdf.begin(), lamp_cdf.end(), pick) - lamp_cdf.begin()));
        const uint32_t lamp = lamps[j];
        const auto c = scene.Corners(lamp);
        const float u = rng.Uniform(), v = rng.Uniform();
        const glm::vec3 y = PointOnCorners(std::span<const glm::vec3>(c.data(), scene.IsQuad(lamp) ? 4 : 3), u, v);
        const glm::vec3 d = y - x;
        const float r2 = glm::dot(d, d);
        const float cos_r = glm::dot(n, d), cos_e = -glm::dot(normals[lamp], d);
        if (!(r2 > 0.f) || cos_r <= 0.f || cos_e <= 0.f) continue;
        // E cos_r cos_e / (pi r^2) A_lamp over the draw's density E A_lamp / (the lamps' power),
        // with d not normalised (each cosine carries a factor r).
        const double r2d = static_cast<double>(r2);
        weights.push_back(static_cast<double>(cos_r) * static_cast<double>(cos_e) / (M_PI * r2d * r2d) * lamp_power);
        segments.push_back({x + lift * n, y + lift * normals[lamp]});
      }
      visible.assign(segments.size(), 0);
      loaded->visibility->TestSegmentsSerial(segments, visible);
      double direct = 0.0;
      for (size_t i = 0; i < segments.size(); ++i) direct += visible[i] ? weights[i] : 0.0;
      direct /= rays_per_leaf;
      gathered[l] = {seen / rays_per_leaf + direct, direct};
    }
  });
  std::vector<double> polygon_loss(scene.polygon_count(), 0.0), polygon_exact(scene.polygon_count(), 0.0);
  for (size_t l = 0; l < leaves.size(); ++l) {
    const LeafPatch& leaf = leaves[l];
    if (scene.MaterialOf(leaf.polygon).emission.y > 0.f) continue;
    polygon_loss[leaf.polygon] += static_cast<double>(leaf.area) * (static_cast<double>(leaf.irradiance.y) - gathered[l].first);
    polygon_exact[leaf.polygon] += static_cast<double>(leaf.area) * gathered[l].first;  // the lamps' own light is not transported
    const glm::vec3 n = normals[leaf.polygon];
    const double a = static_cast<double>(leaf.area);
    const auto [h_exact, h_direct] = gathered[l];
    const double h_solver = static_cast<double>(leaf.irradiance.y);
    all.Add(a, h_solver, h_exact, h_direct);
    facing[n.y > 0.7f ? 0 : n.y < -0.7f ? 1 : 2].Add(a, h_solver, h_exact, h_direct);
    const float pa = polygon_area[leaf.polygon];
    by_polygon_area[pa < 0.01f ? 0 : pa < 0.1f ? 1 : pa < 1.f ? 2 : 3].Add(a, h_solver, h_exact, h_direct);
    const float share = leaf.area / std::max(pa, 1e-30f);
    by_leaf_share[share > 0.99f ? 0 : share >= 1.f / 16 ? 1 : share >= 1.f / 256 ? 2 : 3].Add(a, h_solver, h_exact, h_direct);
  }
  Sums::area_all = all.area;
  std::printf("%s: %zu leaves, %d rays a leaf, absorbed %.4f; irradiance of the non-emitting leaves (green):\n",
              argv[1], leaves.size(), rays_per_leaf, stats.absorbed_fraction);
  const double total = all.exact;
  all.Print("all", total);
  const char* facing_names[] = {"facing up", "facing down", "sideways"};
  for (int i = 0; i < 3; ++i) facing[i].Print(facing_names[i], total);
  const char* area_names[] = {"polygon < 0.01 m^2", "polygon 0.01-0.1 m^2", "polygon 0.1-1 m^2", "polygon >= 1 m^2"};
  for (int i = 0; i < 4; ++i) by_polygon_area[i].Print(area_names[i], total);
  const char* share_names[] = {"leaf = polygon", "leaf >= 1/16 polygon", "leaf >= 1/256 polygon", "leaf < 1/256 polygon"};
  for (int i = 0; i < 4; ++i) by_leaf_share[i].Print(share_names[i], total);
  // HRAD_DUMP=FILE: per polygon, its area, normal, centre, and the solver's
  // and the exact light (area x irradiance), for a script.
  if (const char* dump = std::getenv("HRAD_DUMP")) {
    if (FILE* f = std::fopen(dump, "w")) {
      for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
        if (polygon_exact[p] == 0.0 && polygon_loss[p] == 0.0) continue;
        const auto c = scene.Corners(p);
        glm::dvec3 centre(0.0);
        for (const glm::vec3& v : c) centre += glm::dvec3(v) / static_cast<double>(c.size());
        std::fprintf(f, "%u %.5g %.3f %.3f %.3f %.4f %.4f %.4f %.6g %.6g\n", p, static_cast<double>(polygon_area[p]),
                     static_cast<double>(normals[p].x), static_cast<double>(normals[p].y), static_cast<double>(normals[p].z),
                     centre.x, centre.y, centre.z, polygon_exact[p] + polygon_loss[p], polygon_exact[p]);
      }
      std::fclose(f);
    }
  }
  // HRAD_TOP=N: the N polygons that lose the most light (and gain), where
  // they are.
  if (const char* top = std::getenv("HRAD_TOP")) {
    std::vector<uint32_t> order(scene.polygon_count());
    for (uint32_t p = 0; p < order.size(); ++p) order[p] = p;
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return polygon_loss[a] < polygon_loss[b]; });
    const size_t n = std::min<size_t>(order.size(), static_cast<size_t>(std::max(0, std::atoi(top))));
    auto show = [&](uint32_t p) {
      const auto c = scene.Corners(p);
      glm::vec3 centre(0.f);
      for (const glm::vec3& v : c) centre += v / static_cast<float>(c.size());
      std::printf("  polygon %7u area %7.3f normal (%+.2f %+.2f %+.2f) centre (%7.2f %6.2f %7.2f): lost %+.5f of all, solver/exact %.3f\n", p,
                  static_cast<double>(polygon_area[p]), static_cast<double>(normals[p].x), static_cast<double>(normals[p].y),
                  static_cast<double>(normals[p].z), static_cast<double>(centre.x), static_cast<double>(centre.y),
                  static_cast<double>(centre.z),
                  polygon_loss[p] / total, 1.0 + polygon_loss[p] / std::max(1e-30, polygon_exact[p]));
    };
    std::printf("most lost:\n");
    for (size_t i = 0; i < n; ++i) show(order[i]);
    std::printf("most gained:\n");
    for (size_t i = 0; i < n; ++i) show(order[order.size() - 1 - i]);
  }
  return 0;
}
