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
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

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
    Rng rng(1234);
    const auto n = static_cast<uint32_t>(scene.polygon_count());
    // Half the pairs in one room (mostly visible or blocked by a box), half
    // anywhere in the hall (mostly blocked by walls and boxes).
    for (int i = 0; i < 1000000; ++i) {
      uint32_t p = rng.Below(n);
      uint32_t q = i % 2 ? rng.Below(n) : p / kRoomPolygons * kRoomPolygons + rng.Below(kRoomPolygons);
      segments.push_back({PointOn(scene, p, rng), PointOn(scene, q, rng)});
    }
    for (size_t i = 0; i < segments.size(); ++i) {
      RTCRay ray;
      uint8_t visible;
      if (MakeOcclusionRay(segments[i], visibility->offset(), &ray, &visible)) {
        rays.push_back(ray);
        traced.push_back(static_cast<uint32_t>(i));
      }
    }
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

}  // namespace
}  // namespace hrad

BENCHMARK_MAIN();
