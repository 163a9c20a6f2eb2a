// hrad info: what a scene holds (polygons, area, bounds, emitters, memory).
#include <chrono>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "geometry/polygon.h"
#include "hrad/scene.h"
#include "hrad/solver.h"
#include "solver/memory_plan.h"
#include "util/memory.h"
#include "util/memory_limit.h"

namespace hrad::cli {

namespace {

struct InfoArgs {
  std::string scene;
  bool json = false;
};

struct SceneSummary {
  size_t polygons = 0, quads = 0, triangles = 0, vertices = 0, materials = 0, cameras = 0;
  size_t emitter_polygons = 0;
  double area = 0.0;
  glm::dvec3 emitted_power{0.0};  // W per channel: sum of E * A over emitters
  glm::vec3 lo{INFINITY}, hi{-INFINITY};
  size_t geometry_bytes = 0;
};

SceneSummary Summarise(const Scene& scene) {
  SceneSummary s;
  s.polygons = scene.polygon_count();
  s.vertices = scene.positions.size();
  s.materials = scene.materials.size();
  s.cameras = scene.cameras.size();
  s.geometry_bytes = scene.GeometryBytes();
  for (const auto& p : scene.positions) s.lo = glm::min(s.lo, p), s.hi = glm::max(s.hi, p);
  for (size_t p = 0; p < scene.polygon_count(); ++p) {
    const std::array<glm::vec3, 4> c = scene.Corners(p);
    const int n = scene.VertexCount(p);
    (n == 4 ? s.quads : s.triangles)++;
    const double a = geometry::Area(std::span<const glm::vec3>(c.data(), static_cast<size_t>(n)));
    s.area += a;
    const Material& m = scene.MaterialOf(p);
    if (m.IsEmitter()) {
      ++s.emitter_polygons;
      s.emitted_power += glm::dvec3(m.emission) * a;
    }
  }
  return s;
}

int RunInfo(const InfoArgs& args, const GlobalOptions& global) {
  const auto t0 = std::chrono::steady_clock::now();
  Expected<Scene> scene = LoadSceneForCommand(args.scene, global);
  if (!scene.ok()) return ReportError(scene.status());
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const SceneSummary s = Summarise(*scene);
  const double per_poly = s.polygons ? static_cast<double>(s.geometry_bytes) / static_cast<double>(s.polygons) : 0.0;
  // What `hrad solve` at the defaults would do with its memory (solver/memory_plan.h).
  const MemoryLimit limit = FindMemoryLimit();
  const MemoryPlan plan = PlanMemory(s.polygons, SolverOptions{}.epsilon, Algorithm::kHrc, limit.bytes);
  const char* plan_name = plan.kind == MemoryPlan::Kind::kInCore      ? "in core"
                          : plan.kind == MemoryPlan::Kind::kOutOfCore ? "out of core"
                                                                      : "too large";
  if (args.json) {
    nlohmann::ordered_json j;
    j["scene"] = args.scene;
    j["input_polygons"] = s.polygons;
    j["quads"] = s.quads;
    j["triangles"] = s.triangles;
    j["vertices"] = s.vertices;
    j["materials"] = s.materials;
    j["cameras"] = s.cameras;
    j["area_m2"] = s.area;
    if (s.lo.x <= s.hi.x) {
      j["bounds_min"] = {s.lo.x, s.lo.y, s.lo.z};
      j["bounds_max"] = {s.hi.x, s.hi.y, s.hi.z};
    } else {  // no vertices: no bounds (JSON has no infinity)
      j["bounds_min"] = nullptr;
      j["bounds_max"] = nullptr;
    }
    j["emitter_polygons"] = s.emitter_polygons;
    j["emitted_power_w"] = {s.emitted_power.x, s.emitted_power.y, s.emitted_power.z};
    j["input_geometry_bytes"] = s.geometry_bytes;
    j["bytes_per_polygon"] = per_poly;
    j["load_time_s"] = load_s;
    j["peak_rss_bytes"] = PeakRssBytes();
    j["solve_in_core_estimate_bytes"] = plan.in_core_bytes;
    j["solve_least_limit_bytes"] = plan.least_limit_bytes;
    j["memory_limit_bytes"] = limit.bytes;
    j["memory_limit_source"] = limit.source;
    j["memory_plan"] = plan_name;
    j["memory_plan_budget_bytes"] = plan.budget_bytes;
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  std::printf("scene              %s\n", args.scene.c_str());
  std::printf("input polygons     %zu (%zu quads, %zu triangles)\n", s.polygons, s.quads, s.triangles);
  std::printf("vertices           %zu\n", s.vertices);
  std::printf("materials          %zu\n", s.materials);
  std::printf("cameras            %zu\n", s.cameras);
  std::printf("area               %.6g m^2\n", s.area);
  if (s.lo.x <= s.hi.x) {
    std::printf("bounds             (%g, %g, %g) .. (%g, %g, %g)\n", static_cast<double>(s.lo.x),
                static_cast<double>(s.lo.y), static_cast<double>(s.lo.z), static_cast<double>(s.hi.x),
                static_cast<double>(s.hi.y), static_cast<double>(s.hi.z));
  } else {
    std::printf("bounds             none (no vertices)\n");
  }
  std::printf("emitters           %zu polygons, power (%.6g, %.6g, %.6g) W\n", s.emitter_polygons,
              s.emitted_power.x, s.emitted_power.y, s.emitted_power.z);
  std::printf("input geometry     %zu bytes (%.1f bytes per polygon)\n", s.geometry_bytes, per_poly);
  std::printf("load time          %.3f s\n", load_s);
  std::printf("peak RSS           %llu bytes\n", static_cast<unsigned long long>(PeakRssBytes()));
  const auto mib = [](uint64_t b) { return static_cast<double>(b) / 1048576.0; };
  std::printf("solve memory       about %.0f MiB in core, at least %.0f MiB out of core; this process may use %.0f MiB (%s)\n",
              mib(plan.in_core_bytes), mib(plan.least_limit_bytes), mib(limit.bytes), limit.source.c_str());
  if (plan.kind == MemoryPlan::Kind::kOutOfCore) {
    std::printf("solve plan         %s, --memory %.0f MiB\n", plan_name, mib(plan.budget_bytes));
  } else {
    std::printf("solve plan         %s\n", plan_name);
  }
  return kExitOk;
}

}  // namespace

void AddInfoCommand(CLI::App& app, const GlobalOptions& global, CommandList& commands) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* sub = app.add_subcommand("info", "summarise a scene: polygons, area, bounds, emitters, memory");
  sub->add_option("scene", args->scene, "scene file (.glb, .gltf or .mgf)")->required();
  sub->add_flag("--json", args->json, "print JSON instead of a table");
  commands.push_back({sub, [args, &global] { return RunInfo(*args, global); }});
}

}  // namespace hrad::cli
