// The radiosity textures out of core (solver/texture_pager.h), measured
// apart from the budget: the shooting solver without a budget (so that its
// decisions, and the radiosity, are the same whatever the cap) runs N
// iterations in core, then with its texture chunks paged to an LMDB store
// at each cap and eviction policy. Prints the time, the chunks read back
// and written, the store's traffic and the textures' resident peak, and
// checks that every paged run gives the in-core radiosity bit for bit.
// Not Google Benchmark (doc/storage.md, "Radiosity textures").
//   texture_paging SCENE [--iterations N] [--caps MiB,MiB,...] [--shuffle SEED] [--spatial-order 0|1]
//                  [--policies both|lru]
// --shuffle: the polygons in a random order first (a scene whose polygon
// ids say nothing of where the polygons lie); --spatial-order 1: then in
// spatial order (scene/spatial_order.h), as hrad solve loads a scene.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "hrad/scene_io.h"
#include "scene/spatial_order.h"
#include "solver/shooting_solver.h"
#include "storage/lmdb_page_store.h"
#include "storage/paged_store.h"
#include "visibility/visibility.h"

namespace {

using namespace hrad;

std::vector<float> Bits(const ShootingSolver& solver) {
  std::vector<float> out;
  solver.textures().ForEachRadiosity([&](glm::vec3 b) { out.insert(out.end(), {b.x, b.y, b.z}); });
  return out;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: texture_paging SCENE [--iterations N] [--caps MiB,MiB,...]\n");
    return 2;
  }
  const std::string path = argv[1];
  int iterations = 4;
  bool lru_only = false;  // --policies lru: the default policy alone
  long shuffle_seed = -1;
  bool spatial_order = false;
  std::vector<double> caps_mib = {1, 4, 16};
  for (int i = 2; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--iterations") == 0) {
      iterations = std::atoi(argv[i + 1]);
    } else if (std::strcmp(argv[i], "--spatial-order") == 0) {
      spatial_order = std::atoi(argv[i + 1]) != 0;
    } else if (std::strcmp(argv[i], "--policies") == 0) {
      lru_only = std::strcmp(argv[i + 1], "lru") == 0;
    } else if (std::strcmp(argv[i], "--shuffle") == 0) {
      shuffle_seed = std::atol(argv[i + 1]);
    } else if (std::strcmp(argv[i], "--caps") == 0) {
      caps_mib.clear();
      for (char* p = argv[i + 1]; *p;) {
        caps_mib.push_back(std::strtod(p, &p));
        if (*p == ',') ++p;
      }
    }
  }
  auto scene = LoadScene(path);
  if (!scene.ok()) {
    std::fprintf(stderr, "%s\n", scene.status().message().c_str());
    return 1;
  }
  if (shuffle_seed >= 0) {
    std::vector<uint32_t> order(scene->polygon_count());
    for (uint32_t p = 0; p < order.size(); ++p) order[p] = p;
    std::mt19937_64 rng(static_cast<uint64_t>(shuffle_seed));
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<PolygonIndices> polygons(order.size());
    std::vector<uint32_t> material(order.size());
    for (size_t k = 0; k < order.size(); ++k) {
      polygons[k] = scene->polygons[order[k]];
      material[k] = scene->polygon_material[order[k]];
    }
    scene->polygons = std::move(polygons);
    scene->polygon_material = std::move(material);
  }
  if (spatial_order) OrderPolygonsSpatially(*scene);
  auto visibility = Visibility::Build(*scene);
  if (!visibility.ok()) return 1;
  SolverOptions options;
  options.algorithm = Algorithm::kShoot;

  auto start = std::chrono::steady_clock::now();
  ShootingSolver in_core(*scene, **visibility, options);
  for (int i = 0; i < iterations; ++i) in_core.Iterate();
  const double in_core_s = Seconds(start);
  const std::vector<float> expected = Bits(in_core);
  std::printf("%s: %zu polygons, %u chunks, %d iterations; in core %.2f s, textures %.1f MiB\n", path.c_str(),
              scene->polygon_count(), in_core.textures().chunk_count(), iterations, in_core_s,
              static_cast<double>(in_core.textures().bytes()) / 1048576.0);
  std::printf("| cap | policy | time | / in core | chunks read | written | raw MB read | written | store I/O s | resident peak | same bits |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  int failures = 0;
  for (double cap_mib : caps_mib) {
    for (EvictionPolicy policy : {EvictionPolicy::kLeastRecentlyUsed, EvictionPolicy::kOldestLoaded}) {
      if (lru_only && policy != EvictionPolicy::kLeastRecentlyUsed) continue;
      const std::string folder = (std::filesystem::temp_directory_path() / "hrad-texture-paging-bench").string();
      std::filesystem::remove_all(folder);
      storage::LmdbOptions lmdb;
      lmdb.durable = false;
      auto store = storage::OpenLmdbPageStore(folder, lmdb);
      if (!store.ok()) {
        std::fprintf(stderr, "%s\n", store.status().message().c_str());
        return 1;
      }
      storage::PagedStore paged(**store);
      start = std::chrono::steady_clock::now();
      ShootingSolver solver(*scene, **visibility, options);
      const auto cap = static_cast<uint64_t>(cap_mib * 1048576.0);
      solver.PageTextures(paged, cap, std::max<uint64_t>(cap / 4, uint64_t{2} << 20), policy);
      for (int i = 0; i < iterations; ++i) solver.Iterate();
      const double s = Seconds(start);
      const uint64_t read = solver.textures().chunks_loaded(), written = solver.texture_pager()->chunks_written();
      const uint64_t peak = solver.texture_pager()->resident_peak_bytes();
      if (!solver.FinishSolve().ok()) return 1;
      const bool same = Bits(solver) == expected;
      failures += same ? 0 : 1;
      const storage::StorageStats& io = paged.stats();
      std::printf("| %.2f MiB | %s | %.2f s | %.2f | %llu | %llu | %.1f | %.1f | %.2f | %.1f MiB | %s |\n", cap_mib,
                  policy == EvictionPolicy::kLeastRecentlyUsed ? "least recently used" : "oldest loaded", s,
                  s / in_core_s, static_cast<unsigned long long>(read), static_cast<unsigned long long>(written),
                  static_cast<double>(io.raw_bytes_read) / 1e6, static_cast<double>(io.raw_bytes_written) / 1e6,
                  io.io_seconds, static_cast<double>(peak) / 1048576.0, same ? "yes" : "NO");
      store->reset();
      std::filesystem::remove_all(folder);
    }
  }
  return failures == 0 ? 0 : 1;
}
