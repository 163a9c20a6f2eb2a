// Light reflected by the parts of leaves that no light reaches and that
// send to nothing: points of a leaf inside closed geometry (under a box
// standing on it, inside a wall it meets). A leaf's radiosity is one value
// over its whole area, so those points reflect it as the rest do, and the
// rays of every link from them are blocked: that light is lost. Per leaf,
// the buried fraction is measured by rays (a point is buried when most of
// its hemisphere's first hits are polygons' backs), and the loss is
// sum(rho H A x buried) over what the lamps emit, beside 1 - absorbed.
//   buried_light SCENE [shoot|hrc] [budget MiB] [points per leaf]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <glm/geometric.hpp>

#include "bench/diagnostic_scene.h"
#include "hrad/solver.h"
#include "util/random.h"
#include "visibility/visibility.h"

int main(int argc, char** argv) {
  using namespace hrad;
  if (argc < 2) {
    std::fprintf(stderr, "usage: buried_light SCENE [shoot|hrc] [budget MiB] [points per leaf]\n");
    return 2;
  }
  auto loaded = LoadDiagnosticScene(argv[1]);
  if (!loaded) return 1;
  const SolverOptions options = DiagnosticOptions(argc, argv);
  const int points = argc > 4 ? std::max(1, std::atoi(argv[4])) : 16;
  constexpr int kRays = 8;
  SolveStats stats;
  auto solution = Solve(loaded->scene, options, &stats);
  if (!solution.ok()) {
    std::fprintf(stderr, "%s\n", solution.status().message().c_str());
    return 1;
  }
  const Scene& scene = loaded->scene;
  std::vector<glm::vec3> normals(scene.polygon_count());
  for (size_t p = 0; p < scene.polygon_count(); ++p) {
    normals[p] = glm::normalize(AreaNormal(scene, p));
  }
  const float lift = loaded->visibility->offset();
  double emitted = 0.0, reflected = 0.0, lost = 0.0, buried_area = 0.0, area_sum = 0.0;
  double on_backs = 0.0, escaped = 0.0;  // reflected light whose first hit is a back, or nothing
  uint64_t leaves = 0, leaves_buried = 0;
  std::vector<Ray> rays;
  std::vector<Hit> hits;
  (*solution)->ForEachLeaf([&](const LeafPatch& leaf) {
    const Material& m = scene.MaterialOf(leaf.polygon);
    const double a = static_cast<double>(leaf.area);
    emitted += a * static_cast<double>(m.emission.x + m.emission.y + m.emission.z);
    const glm::vec3 n = normals[leaf.polygon];
    Rng rng(0xB0B, leaves++);
    rays.clear();
    for (int i = 0; i < points; ++i) {
      const float u = rng.Uniform(), v = rng.Uniform();
      const glm::vec3 x = PointOnCorners(leaf.corners, u, v);
      for (int k = 0; k < kRays; ++k) {
        const float r1 = rng.Uniform(), r2 = rng.Uniform();
        rays.push_back({x + lift * n, CosineDirection(n, r1, r2)});
      }
    }
    hits.assign(rays.size(), Hit{});
    loaded->visibility->IntersectSerial(rays, hits);
    int buried = 0, backs = 0, misses = 0;
    for (int i = 0; i < points; ++i) {
      int back = 0;
      for (int k = 0; k < kRays; ++k) {
        const Hit& h = hits[static_cast<size_t>(i * kRays + k)];
        if (h.hit() && glm::dot(normals[h.polygon], rays[static_cast<size_t>(i * kRays + k)].direction) > 0.f) ++back;
        if (!h.hit()) ++misses;
      }
      backs += back;
      if (2 * back > kRays) ++buried;
    }
    const double f = static_cast<double>(buried) / points;
    const glm::vec3 rh = m.reflectance * leaf.irradiance;
    const double refl = a * static_cast<double>(rh.x + rh.y + rh.z);
    reflected += refl;
    lost += refl * f;
    const double all_rays = static_cast<double>(points) * kRays;
    const glm::vec3 em = m.emission;
    const double leaving = refl + a * static_cast<double>(em.x + em.y + em.z);
    on_backs += leaving * backs / all_rays;
    escaped += leaving * misses / all_rays;
    buried_area += a * f;
    area_sum += a;
    if (buried > 0) ++leaves_buried;
  });
  std::printf("leaves %llu (%llu partly buried), buried area %.4f of %.1f m^2\n",
              static_cast<unsigned long long>(leaves), static_cast<unsigned long long>(leaves_buried),
              buried_area / area_sum, area_sum);
  std::printf("absorbed %.4f, reflected %.4f, reflected by buried points %.4f (of the emitted power)\n",
              stats.absorbed_fraction, reflected / emitted, lost / emitted);
  // What leaves every leaf (emitted and reflected) and lands on a back or
  // nowhere: with the absorbed fraction, 1 in a scene that conserves.
  std::printf("leaving onto backs %.4f, escaping %.4f, balance %.4f\n", on_backs / emitted, escaped / emitted,
              stats.absorbed_fraction + (on_backs + escaped) / emitted);
  return 0;
}
