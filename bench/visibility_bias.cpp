// The bias of a link's visibility estimate on a scene's own coarse links:
// the pairs of input polygons that carry the most light (the largest
// F x A of unoccluded coupling, where a budgeted solve gathers coarse
// links), each estimated with the default rays over many seeds against the
// same estimator with 64 rays over several (its limit), weighted by the
// pair's F x A. A consistent, unbiased estimator gives a ratio near 1 at
// four rays as at 64; one that is biased low (or high) at four rays darkens
// (or brightens) every coarse link (doc/solver.md, "A link's visibility rays").
//   visibility_bias SCENE [pairs] [rays]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "bench/diagnostic_scene.h"
#include "hierarchy/hierarchy.h"
#include "transport/transfer.h"
#include "util/parallel.h"
#include "util/random.h"

int main(int argc, char** argv) {
  using namespace hrad;
  if (argc < 2) {
    std::fprintf(stderr, "usage: visibility_bias SCENE [pairs] [rays]\n");
    return 2;
  }
  auto loaded = LoadDiagnosticScene(argv[1]);
  if (!loaded) return 1;
  const size_t want = argc > 2 ? static_cast<size_t>(std::max(1, std::atoi(argv[2]))) : 3000;
  const int rays = argc > 3 ? std::clamp(std::atoi(argv[3]), 1, 64) : 4;
  const Hierarchy h(loaded->scene);
  const uint32_t polygons = static_cast<uint32_t>(loaded->scene.polygon_count());
  // Candidate pairs: every polygon against 64 others drawn at random.
  struct Pair {
    uint32_t r, e;
    double coupling;  // F x A_R, unoccluded
  };
  const TransferEvaluator open(h, nullptr, TransferOptions{});
  std::vector<std::vector<Pair>> found(polygons);
  ThreadPool::Default().ParallelFor(polygons, 64, [&](size_t begin, size_t end) {
    for (size_t r = begin; r < end; ++r) {
      Rng rng(0xB1A5, r);
      for (int k = 0; k < 64; ++k) {
        const uint32_t e = rng.Below(polygons);
        if (e == r || open.FacesAway(static_cast<uint32_t>(r), e)) continue;
        const double f = static_cast<double>(open.Unoccluded(NodeId::Element(static_cast<uint32_t>(r)), NodeId::Element(e)));
        if (f > 0.0) found[r].push_back({static_cast<uint32_t>(r), e, f * static_cast<double>(h.Area(static_cast<uint32_t>(r)))});
      }
    }
  });
  std::vector<Pair> pairs;
  for (auto& v : found) pairs.insert(pairs.end(), v.begin(), v.end());
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.coupling > b.coupling; });
  if (pairs.size() > want) pairs.resize(want);
  constexpr int kSeeds = 32, kLimitSeeds = 8;
  std::vector<double> estimate(pairs.size()), limit(pairs.size());
  ThreadPool::Default().ParallelFor(pairs.size(), 16, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      double sum = 0.0, sum_limit = 0.0;
      for (int s = 1; s <= kSeeds; ++s) {
        TransferOptions o;
        o.visibility_samples = rays;
        o.seed = static_cast<uint64_t>(s);
        sum += static_cast<double>(
            TransferEvaluator(h, loaded->visibility.get(), o).Evaluate(NodeId::Element(pairs[i].r), NodeId::Element(pairs[i].e)).visibility);
      }
      for (int s = 1; s <= kLimitSeeds; ++s) {
        TransferOptions o;
        o.visibility_samples = 64;
        o.seed = static_cast<uint64_t>(1000 + s);
        sum_limit += static_cast<double>(
            TransferEvaluator(h, loaded->visibility.get(), o).Evaluate(NodeId::Element(pairs[i].r), NodeId::Element(pairs[i].e)).visibility);
      }
      estimate[i] = sum / kSeeds;
      limit[i] = sum_limit / kLimitSeeds;
    }
  });
  double w_est = 0.0, w_lim = 0.0, w_open = 0.0, partial_est = 0.0, partial_lim = 0.0;
  size_t partial = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    w_est += pairs[i].coupling * estimate[i];
    w_lim += pairs[i].coupling * limit[i];
    w_open += pairs[i].coupling;
    if (limit[i] > 0.02 && limit[i] < 0.98) {
      ++partial;
      partial_est += pairs[i].coupling * estimate[i];
      partial_lim += pairs[i].coupling * limit[i];
    }
  }
  std::printf("%zu pairs (%zu partly occluded): visible coupling at %d rays %.4f, at 64 rays %.4f of the open (ratio %.4f; partly occluded pairs %.4f)\n",
              pairs.size(), partial, rays, w_est / w_open, w_lim / w_open, w_est / w_lim,
              partial_lim > 0.0 ? partial_est / partial_lim : 0.0);
  return 0;
}
