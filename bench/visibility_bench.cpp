// Visibility micro-benchmarks on a hall of ~1 M polygons (a grid of rooms
// with partition walls, full of boxes) and 1 M incoherent segments between
// random points on random polygons (fixed seed).
//
//   HradSerial / RawOccluded1           one thread: hrad's TestSegmentsSerial
//                                       against a bare rtcOccluded1 loop over
//                                       the same prepared rays, same BVH
//   HradThreaded / RawOccluded1Threaded the same on all hardware threads
//   SerialRatio / ThreadedRatio         both interleaved in one benchmark:
//                                       counter ratio = hrad rays/s / raw rays/s
//   RawOccluded1M / RawOccluded8/16     the stream and packet APIs on the same rays
//   Flags/<flags>/<quality>             a fresh BVH per scene-flag set: build
//                                       time, bytes per polygon, rtcOccluded1 rays/s
//
// Not Google Benchmark: `visibility_bench --variants [SCENE]` prints a table of
// BVH variants (geometry type, scene flags, build quality, shared or copied
// vertices) on the bench hall or on SCENE (.glb): bytes per polygon from
// Embree's memory monitor (and the resident-set growth beside it), build
// seconds, rtcOccluded1 rays/s on 1 and 2 threads, and how many answers
// differ from the first row's. The table is in doc/visibility.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <glm/geometric.hpp>

#include "hrad/scene_io.h"

#include "util/parallel.h"
#include "util/random.h"
#include "visibility/embree_visibility.h"
#include "visibility/visibility.h"

namespace hrad {
namespace {

using glm::vec3;
using Clock = std::chrono::steady_clock;

constexpr uint32_t kRoomPolygons = 2500;

void AddBox(Scene& s, vec3 lo, vec3 hi) {
  uint32_t c[8];
  for (int i = 0; i < 8; ++i) c[i] = s.AddVertex(vec3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z));
  s.AddQuad(c[0], c[1], c[5], c[4], 0);  // y = lo
  s.AddQuad(c[2], c[6], c[7], c[3], 0);  // y = hi
  s.AddQuad(c[0], c[4], c[6], c[2], 0);  // x = lo
  s.AddQuad(c[1], c[3], c[7], c[5], 0);  // x = hi
  s.AddTriangle(c[4], c[5], c[7], 0);    // top, as two triangles
  s.AddTriangle(c[4], c[7], c[6], 0);
}

void AddQuad(Scene& s, vec3 o, vec3 e1, vec3 e2) {
  s.AddQuad(s.AddVertex(o), s.AddVertex(o + e1), s.AddVertex(o + e1 + e2), s.AddVertex(o + e2), 0);
}

// 20 x 20 rooms of 8 x 8 x 3 m, each with a floor, a ceiling, partition walls
// 2 m high on two sides, and 416 boxes of 6 polygons (a quarter of the floor
// covered): 1,000,000 polygons, each room's polygons consecutive.
Scene MakeHall() {
  constexpr int kRooms = 20, kBoxes = 416;
  static_assert(kRoomPolygons == 4 + 6 * kBoxes);
  constexpr float kRoom = 8.f, kHeight = 3.f, kWall = 2.f;
  Scene s;
  s.AddMaterial(Material{});
  Rng rng(42);
  for (int ry = 0; ry < kRooms; ++ry) {
    for (int rx = 0; rx < kRooms; ++rx) {
      const vec3 o(kRoom * static_cast<float>(rx), kRoom * static_cast<float>(ry), 0.f);
      AddQuad(s, o, {kRoom, 0, 0}, {0, kRoom, 0});
      AddQuad(s, o + vec3(0, 0, kHeight), {0, kRoom, 0}, {kRoom, 0, 0});
      AddQuad(s, o, {0, kRoom, 0}, {0, 0, kWall});
      AddQuad(s, o, {0, 0, kWall}, {kRoom, 0, 0});
      for (int b = 0; b < kBoxes; ++b) {
        vec3 size(rng.Range(0.05f, 0.35f), rng.Range(0.05f, 0.35f), rng.Range(0.1f, 1.2f));
        vec3 lo = o + vec3(rng.Range(0.1f, kRoom - 0.7f), rng.Range(0.1f, kRoom - 0.7f), 0.f);
        AddBox(s, lo, lo + size);
      }
    }
  }
  return s;
}

vec3 PointOn(const Scene& s, size_t p, Rng& rng) {
  const auto& idx = s.polygons[p];
  vec3 v0 = s.positions[idx[0]], v1 = s.positions[idx[1]], v3 = s.positions[idx[3]];
  float a = rng.Uniform(), b = rng.Uniform();
  if (!s.IsQuad(p)) {
    if (a + b > 1.f) a = 1.f - a, b = 1.f - b;
    v3 = s.positions[idx[2]];
  }
  return v0 + a * (v1 - v0) + b * (v3 - v0);
}

// A uniform random point on polygon p, a triangle or any planar convex quad
// (the two triangles v0 v1 v2 and v0 v2 v3 chosen by area).
vec3 PointOnAny(const Scene& s, size_t p, Rng& rng) {
  const auto c = s.Corners(p);
  vec3 a = c[0], b = c[1], d = c[2];
  if (s.IsQuad(p)) {
    const float a1 = glm::length(glm::cross(c[1] - c[0], c[2] - c[0]));
    const float a2 = glm::length(glm::cross(c[2] - c[0], c[3] - c[0]));
    if (rng.Uniform() * (a1 + a2) >= a1) b = c[2], d = c[3];
  }
  float u = rng.Uniform(), v = rng.Uniform();
  if (u + v > 1.f) u = 1.f - u, v = 1.f - v;
  return a + u * (b - a) + v * (d - a);
}

// 1 M segments. Half the pairs in one room (mostly visible or blocked by a
// box), half anywhere in the hall (mostly blocked by walls and boxes). For a
// scene that is not the bench hall (hall = false) a "room" is a run of
// kRoomPolygons consecutive polygons.
std::vector<Segment> MakeSegments(const Scene& scene, bool hall) {
  std::vector<Segment> segments;
  Rng rng(1234);
  const auto n = static_cast<uint32_t>(scene.polygon_count());
  const uint32_t room = std::min(kRoomPolygons, n);
  for (int i = 0; i < 1000000; ++i) {
    uint32_t p = rng.Below(n);
    uint32_t q = i % 2 ? rng.Below(n) : std::min(n - 1, p / room * room + rng.Below(room));
    if (hall) {
      segments.push_back({PointOn(scene, p, rng), PointOn(scene, q, rng)});
    } else {
      segments.push_back({PointOnAny(scene, p, rng), PointOnAny(scene, q, rng)});
    }
  }
  return segments;
}

// The rays TestSegments traces, and their segment indices.
void PrepareRays(const std::vector<Segment>& segments, float offset, std::vector<RTCRay>* rays,
                 std::vector<uint32_t>* traced) {
  for (size_t i = 0; i < segments.size(); ++i) {
    RTCRay ray;
    uint8_t visible;
    if (MakeOcclusionRay(segments[i], offset, &ray, &visible)) {
      rays->push_back(ray);
      traced->push_back(static_cast<uint32_t>(i));
    }
  }
}

struct Fixture {
  Scene scene;
  std::unique_ptr<Visibility> visibility;
  std::vector<Segment> segments;
  std::vector<RTCRay> rays;        // the rays TestSegments traces, prepared once
  std::vector<uint32_t> traced;    // their segment indices
  double build_seconds = 0;
  std::unique_ptr<ThreadPool> pool;

  Fixture() {
    scene = MakeHall();
    pool = std::make_unique<ThreadPool>(0);
    VisibilityOptions options;
    options.pool = pool.get();
    auto start = Clock::now();
    auto v = Visibility::Build(scene, options);
    build_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    if (!v.ok()) {
      std::fprintf(stderr, "build failed: %s\n", v.status().message().c_str());
      std::abort();
    }
    visibility = std::move(v).value();
    segments = MakeSegments(scene, /*hall=*/true);
    PrepareRays(segments, visibility->offset(), &rays, &traced);
  }
};

Fixture& Get() {
  static Fixture fixture;
  return fixture;
}

void SetCounters(benchmark::State& state, size_t rays) {
  Fixture& f = Get();
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * rays));
  state.counters["build_s"] = f.build_seconds;
  state.counters["bytes_per_polygon"] =
      static_cast<double>(f.visibility->bytes()) / static_cast<double>(f.scene.polygon_count());
  state.counters["threads"] = f.pool->thread_count();
}

void RawLoop(RTCScene scene, const std::vector<RTCRay>& rays, size_t begin, size_t end, uint8_t* visible) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (size_t i = begin; i < end; ++i) {
    RTCRay ray = rays[i];
    rtcOccluded1(scene, &context, &ray);
    visible[i] = ray.tfar >= 0.f;
  }
}

void RawThreaded(RTCScene scene, const std::vector<RTCRay>& rays, unsigned threads, uint8_t* visible) {
  std::vector<std::thread> workers;
  const size_t n = rays.size();
  for (unsigned t = 0; t < threads; ++t) {
    workers.emplace_back([&, t] { RawLoop(scene, rays, n * t / threads, n * (t + 1) / threads, visible); });
  }
  for (auto& w : workers) w.join();
}

void HradSerial(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<uint8_t> visible(f.segments.size());
  for (auto _ : state) {
    f.visibility->TestSegmentsSerial(f.segments, visible);
    benchmark::DoNotOptimize(visible.data());
  }
  SetCounters(state, f.segments.size());
  state.counters["visible_fraction"] =
      static_cast<double>(std::count(visible.begin(), visible.end(), 1)) / static_cast<double>(visible.size());
}

void RawOccluded1(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<uint8_t> visible(f.rays.size());
  RTCScene scene = EmbreeSceneForTesting(*f.visibility);
  for (auto _ : state) {
    RawLoop(scene, f.rays, 0, f.rays.size(), visible.data());
    benchmark::DoNotOptimize(visible.data());
  }
  SetCounters(state, f.rays.size());
}

void HradThreaded(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<uint8_t> visible(f.segments.size());
  for (auto _ : state) {
    f.visibility->TestSegments(f.segments, visible);
    benchmark::DoNotOptimize(visible.data());
  }
  SetCounters(state, f.segments.size());
}

void RawOccluded1Threaded(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<uint8_t> visible(f.rays.size());
  RTCScene scene = EmbreeSceneForTesting(*f.visibility);
  for (auto _ : state) {
    RawThreaded(scene, f.rays, f.pool->thread_count(), visible.data());
    benchmark::DoNotOptimize(visible.data());
  }
  SetCounters(state, f.rays.size());
}

// Interleaves hrad and raw runs so that both see the same machine state.
template <bool kThreaded>
void Ratio(benchmark::State& state) {
  Fixture& f = Get();
  std::vector<uint8_t> visible(f.segments.size()), raw_visible(f.rays.size());
  RTCScene scene = EmbreeSceneForTesting(*f.visibility);
  double hrad_s = 0, raw_s = 0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    if (kThreaded) {
      f.visibility->TestSegments(f.segments, visible);
    } else {
      f.visibility->TestSegmentsSerial(f.segments, visible);
    }
    auto t1 = Clock::now();
    if (kThreaded) {
      RawThreaded(scene, f.rays, f.pool->thread_count(), raw_visible.data());
    } else {
      RawLoop(scene, f.rays, 0, f.rays.size(), raw_visible.data());
    }
    auto t2 = Clock::now();
    hrad_s += std::chrono::duration<double>(t1 - t0).count();
    raw_s += std::chrono::duration<double>(t2 - t1).count();
  }
  // Same answers, or the comparison means nothing.
  for (size_t k = 0; k < f.traced.size(); ++k) {
    if (visible[f.traced[k]] != raw_visible[k]) state.SkipWithError("hrad and raw Embree disagree");
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["hrad_rays_per_s"] = n * static_cast<double>(f.segments.size()) / hrad_s;
  state.counters["raw_rays_per_s"] = n * static_cast<double>(f.rays.size()) / raw_s;
  state.counters["ratio"] = state.counters["hrad_rays_per_s"] / state.counters["raw_rays_per_s"];
}

void RawOccluded1M(benchmark::State& state) {
  Fixture& f = Get();
  const auto m = static_cast<size_t>(state.range(0));
  RTCScene scene = EmbreeSceneForTesting(*f.visibility);
  std::vector<RTCRay> rays(f.rays.size());
  for (auto _ : state) {
    std::copy(f.rays.begin(), f.rays.end(), rays.begin());
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (size_t i = 0; i < rays.size(); i += m) {
      rtcOccluded1M(scene, &context, &rays[i], static_cast<unsigned>(std::min(m, rays.size() - i)), sizeof(RTCRay));
    }
    benchmark::DoNotOptimize(rays.data());
  }
  SetCounters(state, f.rays.size());
}

template <int N, typename Packet, void (*kOccluded)(const int*, RTCScene, RTCIntersectContext*, Packet*)>
void RawPacket(benchmark::State& state) {
  Fixture& f = Get();
  RTCScene scene = EmbreeSceneForTesting(*f.visibility);
  std::vector<uint8_t> visible(f.rays.size());
  for (auto _ : state) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (size_t i = 0; i < f.rays.size(); i += N) {
      alignas(64) Packet p;
      alignas(64) int valid[N];
      const size_t count = std::min<size_t>(N, f.rays.size() - i);
      for (size_t k = 0; k < static_cast<size_t>(N); ++k) {
        const RTCRay& r = f.rays[i + std::min(k, count - 1)];
        valid[k] = k < count ? -1 : 0;
        p.org_x[k] = r.org_x, p.org_y[k] = r.org_y, p.org_z[k] = r.org_z;
        p.dir_x[k] = r.dir_x, p.dir_y[k] = r.dir_y, p.dir_z[k] = r.dir_z;
        p.tnear[k] = r.tnear, p.tfar[k] = r.tfar, p.time[k] = 0.f;
        p.mask[k] = UINT32_MAX, p.id[k] = 0, p.flags[k] = 0;
      }
      kOccluded(valid, scene, &context, &p);
      for (size_t k = 0; k < count; ++k) visible[i + k] = p.tfar[k] >= 0.f;
    }
    benchmark::DoNotOptimize(visible.data());
  }
  SetCounters(state, f.rays.size());
}

// A fresh BVH over the same buffers with other scene flags and build quality.
void Flags(benchmark::State& state) {
  Fixture& f = Get();
  const auto flags = static_cast<RTCSceneFlags>(state.range(0));
  const auto quality = static_cast<RTCBuildQuality>(state.range(1));
  static std::atomic<int64_t> bytes{0};
  bytes = 0;
  RTCDevice device = rtcNewDevice("verbose=0");
  rtcSetDeviceMemoryMonitorFunction(
      device, [](void*, ssize_t b, bool) { return bytes.fetch_add(b), true; }, nullptr);
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, flags);
  rtcSetSceneBuildQuality(scene, quality);
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_QUAD);
  std::vector<glm::vec3> positions(f.scene.positions);
  positions.reserve(positions.size() + 1);
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, positions.data(), 0, 12,
                             positions.size());
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, f.scene.polygons.data(), 0, 16,
                             f.scene.polygons.size());
  rtcSetGeometryBuildQuality(g, quality);
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  auto start = Clock::now();
  rtcCommitScene(scene);
  const double build_s = std::chrono::duration<double>(Clock::now() - start).count();
  std::vector<uint8_t> visible(f.rays.size());
  for (auto _ : state) {
    RawLoop(scene, f.rays, 0, f.rays.size(), visible.data());
    benchmark::DoNotOptimize(visible.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * f.rays.size()));
  state.counters["build_s"] = build_s;
  state.counters["bytes_per_polygon"] =
      static_cast<double>(bytes.load()) / static_cast<double>(f.scene.polygon_count());
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
}

BENCHMARK(HradSerial)->Unit(benchmark::kMillisecond);
BENCHMARK(RawOccluded1)->Unit(benchmark::kMillisecond);
BENCHMARK(HradThreaded)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(RawOccluded1Threaded)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Ratio<false>)->Name("SerialRatio")->Unit(benchmark::kMillisecond);
BENCHMARK(Ratio<true>)->Name("ThreadedRatio")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(RawOccluded1M)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond);
BENCHMARK(RawPacket<8, RTCRay8, rtcOccluded8>)->Name("RawOccluded8")->Unit(benchmark::kMillisecond);
BENCHMARK(RawPacket<16, RTCRay16, rtcOccluded16>)->Name("RawOccluded16")->Unit(benchmark::kMillisecond);
BENCHMARK(Flags)
    ->ArgNames({"flags", "quality"})
    ->Args({RTC_SCENE_FLAG_COMPACT | RTC_SCENE_FLAG_ROBUST, RTC_BUILD_QUALITY_MEDIUM})
    ->Args({RTC_SCENE_FLAG_COMPACT, RTC_BUILD_QUALITY_MEDIUM})
    ->Args({RTC_SCENE_FLAG_ROBUST, RTC_BUILD_QUALITY_MEDIUM})
    ->Args({RTC_SCENE_FLAG_NONE, RTC_BUILD_QUALITY_MEDIUM})
    ->Args({RTC_SCENE_FLAG_COMPACT | RTC_SCENE_FLAG_ROBUST, RTC_BUILD_QUALITY_HIGH})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// --variants: one fresh Embree device and scene per row.

struct Variant {
  const char* name;
  bool quads;  // RTC_GEOMETRY_TYPE_QUAD (a triangle as v3 = v2), else triangle pairs
  RTCSceneFlags flags;
  RTCBuildQuality quality;
  bool shared_vertices;  // rtcSetSharedGeometryBuffer over the Scene's positions, else a copy
  const char* config = "";  // rtcNewDevice configuration (e.g. the BVH's branching factor)
};

int64_t ResidentBytes() {
  long pages = 0, resident = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<int64_t>(resident) * sysconf(_SC_PAGESIZE);
}

struct VariantScene {
  std::atomic<int64_t> bytes{0};
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  double build_s = 0;
  int64_t rss_bytes = 0;
  ~VariantScene() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

// `padded` holds the Scene's positions with spare capacity (Embree reads 16
// bytes from a vertex's start).
void BuildVariant(const Scene& s, const std::vector<vec3>& padded, const Variant& v, VariantScene* out) {
  const int64_t rss0 = ResidentBytes();
  out->device = rtcNewDevice((std::string("verbose=0,") + v.config).c_str());
  rtcSetDeviceMemoryMonitorFunction(
      out->device,
      [](void* user, ssize_t b, bool) {
        static_cast<VariantScene*>(user)->bytes.fetch_add(b);
        return true;
      },
      out);
  const auto start = Clock::now();
  out->scene = rtcNewScene(out->device);
  rtcSetSceneFlags(out->scene, v.flags);
  rtcSetSceneBuildQuality(out->scene, v.quality);
  RTCGeometry g = rtcNewGeometry(out->device, v.quads ? RTC_GEOMETRY_TYPE_QUAD : RTC_GEOMETRY_TYPE_TRIANGLE);
  const size_t nv = padded.size();
  if (v.shared_vertices) {
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, padded.data(), 0, sizeof(vec3), nv);
  } else {
    void* vertices = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, sizeof(vec3), nv);
    std::memcpy(vertices, padded.data(), nv * sizeof(vec3));
  }
  if (v.quads) {
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, s.polygons.data(), 0,
                               sizeof(PolygonIndices), s.polygons.size());
  } else {
    // Embree's split of a quad: v0 v1 v3 and v2 v3 v1 (diagonal v1-v3).
    size_t triangles = 0;
    for (size_t p = 0; p < s.polygon_count(); ++p) triangles += s.IsQuad(p) ? 2 : 1;
    auto* idx = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), triangles));
    for (size_t p = 0; p < s.polygon_count(); ++p) {
      const auto& q = s.polygons[p];
      if (s.IsQuad(p)) {
        const uint32_t t[6] = {q[0], q[1], q[3], q[2], q[3], q[1]};
        std::memcpy(idx, t, sizeof(t));
        idx += 6;
      } else {
        const uint32_t t[3] = {q[0], q[1], q[2]};
        std::memcpy(idx, t, sizeof(t));
        idx += 3;
      }
    }
  }
  rtcCommitGeometry(g);
  rtcAttachGeometry(out->scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(out->scene);
  out->build_s = std::chrono::duration<double>(Clock::now() - start).count();
  out->rss_bytes = ResidentBytes() - rss0;
}

// Best of `repeats` passes over all rays on `threads` threads.
// On a loaded machine wall time mostly measures the neighbours: one thread is
// timed by its own CPU time (CLOCK_THREAD_CPUTIME_ID), two by wall time.
double ThreadSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double RaysPerSecond(RTCScene scene, const std::vector<RTCRay>& rays, unsigned threads, std::vector<uint8_t>* visible,
                     int repeats = 3) {
  double best = 0;
  for (int r = 0; r < repeats; ++r) {
    if (threads == 1) {
      const double c0 = ThreadSeconds();
      RawLoop(scene, rays, 0, rays.size(), visible->data());
      best = std::max(best, static_cast<double>(rays.size()) / (ThreadSeconds() - c0));
      continue;
    }
    const auto t0 = Clock::now();
    if (threads == 1) {
      RawLoop(scene, rays, 0, rays.size(), visible->data());
    } else {
      RawThreaded(scene, rays, threads, visible->data());
    }
    best = std::max(best, static_cast<double>(rays.size()) / std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return best;
}

int RunVariants(const std::string& path) {
  Scene loaded;
  if (!path.empty()) {
    auto s = LoadScene(path);
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.status().message().c_str());
      return 1;
    }
    loaded = std::move(s).value();
  } else {
    loaded = MakeHall();
  }
  const Scene& scene = loaded;
  const double n = static_cast<double>(scene.polygon_count());
  size_t quads = 0;
  for (size_t p = 0; p < scene.polygon_count(); ++p) quads += scene.IsQuad(p);
  std::printf("scene %s: %zu polygons (%zu quads), %zu vertices\n", path.empty() ? "bench hall" : path.c_str(),
              scene.polygon_count(), quads, scene.positions.size());

  // hrad's own Visibility as it is built for a solve (the loaded Scene as is).
  std::vector<Segment> segments;
  std::vector<RTCRay> rays;
  std::vector<uint32_t> traced;
  {
    ThreadPool one(1), two(2);
    VisibilityOptions options;
    options.pool = &one;
    const int64_t rss0 = ResidentBytes();
    const auto t0 = Clock::now();
    auto v = Visibility::Build(scene, options);
    const double build_s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (!v.ok()) {
      std::fprintf(stderr, "build failed: %s\n", v.status().message().c_str());
      return 1;
    }
    const int64_t rss = ResidentBytes() - rss0;
    segments = MakeSegments(scene, path.empty());
    PrepareRays(segments, (*v)->offset(), &rays, &traced);
    std::vector<uint8_t> visible(segments.size());
    double r1 = 0, r2 = 0;
    for (int r = 0; r < 3; ++r) {
      const double c0 = ThreadSeconds();
      (*v)->TestSegmentsSerial(segments, visible);
      r1 = std::max(r1, 1e6 / (ThreadSeconds() - c0));
    }
    // TestSegments runs on the Visibility's pool: a second Visibility on two threads.
    options.pool = &two;
    auto v2 = Visibility::Build(scene, options);
    if (!v2.ok()) return 1;
    for (int r = 0; r < 3; ++r) {
      auto a = Clock::now();
      (*v2)->TestSegments(segments, visible);
      r2 = std::max(r2, 1e6 / std::chrono::duration<double>(Clock::now() - a).count());
    }
    std::printf("%zu segments, %zu traced, %.3f visible\n", segments.size(), rays.size(),
                static_cast<double>(std::count(visible.begin(), visible.end(), 1)) / static_cast<double>(visible.size()));
    std::printf("%-34s %8s %8s %7s %10s %10s %9s\n", "variant", "B/poly", "RSS/poly", "build_s", "1t cpu r/s",
                "rays/s 2t", "differ");
    std::printf("%-34s %8.1f %8.1f %7.2f %10.0f %10.0f %9s\n",
                (*v)->shares_positions() ? "hrad Visibility (shares vertices)" : "hrad Visibility (copies vertices)",
                static_cast<double>((*v)->bytes()) / n, static_cast<double>(rss) / n, build_s, r1, r2, "-");
  }

  std::vector<vec3> padded(scene.positions);
  padded.reserve(padded.size() + 1);
  const auto CR = static_cast<RTCSceneFlags>(RTC_SCENE_FLAG_COMPACT | RTC_SCENE_FLAG_ROBUST);
  const Variant variants[] = {
      {"quad compact+robust medium shared", true, CR, RTC_BUILD_QUALITY_MEDIUM, true},
      {"  same, BVH4 (quad_accel=bvh4.quad4i)", true, CR, RTC_BUILD_QUALITY_MEDIUM, true, "quad_accel=bvh4.quad4i"},
      {"  same, BVH8 (quad_accel=bvh8.quad4i)", true, CR, RTC_BUILD_QUALITY_MEDIUM, true, "quad_accel=bvh8.quad4i"},
      {"quad compact+robust medium copy", true, CR, RTC_BUILD_QUALITY_MEDIUM, false},
      {"quad compact+robust low", true, CR, RTC_BUILD_QUALITY_LOW, true},
      {"quad compact+robust high", true, CR, RTC_BUILD_QUALITY_HIGH, true},
      {"quad robust medium", true, RTC_SCENE_FLAG_ROBUST, RTC_BUILD_QUALITY_MEDIUM, true},
      {"quad robust low", true, RTC_SCENE_FLAG_ROBUST, RTC_BUILD_QUALITY_LOW, true},
      {"quad robust high", true, RTC_SCENE_FLAG_ROBUST, RTC_BUILD_QUALITY_HIGH, true},
      {"quad compact medium (not robust)", true, RTC_SCENE_FLAG_COMPACT, RTC_BUILD_QUALITY_MEDIUM, true},
      {"quad none medium (not robust)", true, RTC_SCENE_FLAG_NONE, RTC_BUILD_QUALITY_MEDIUM, true},
      {"tri compact+robust medium", false, CR, RTC_BUILD_QUALITY_MEDIUM, true},
      {"tri compact+robust high", false, CR, RTC_BUILD_QUALITY_HIGH, true},
      {"tri robust medium", false, RTC_SCENE_FLAG_ROBUST, RTC_BUILD_QUALITY_MEDIUM, true},
  };
  std::vector<uint8_t> reference;
  for (const Variant& v : variants) {
    VariantScene built;
    BuildVariant(scene, padded, v, &built);
    std::vector<uint8_t> visible(rays.size());
    const double r1 = RaysPerSecond(built.scene, rays, 1, &visible);
    const double r2 = RaysPerSecond(built.scene, rays, 2, &visible);
    size_t differ = 0;
    if (reference.empty()) {
      reference = visible;
    } else {
      for (size_t i = 0; i < visible.size(); ++i) differ += visible[i] != reference[i];
    }
    std::printf("%-34s %8.1f %8.1f %7.2f %10.0f %10.0f %9zu\n", v.name, static_cast<double>(built.bytes.load()) / n,
                static_cast<double>(built.rss_bytes) / n, built.build_s, r1, r2, differ);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace hrad

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "--variants") == 0) return hrad::RunVariants(argc >= 3 ? argv[2] : "");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
