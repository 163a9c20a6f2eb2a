#include "solver/exposed_radiosity.h"

#include <algorithm>

#include "util/parallel.h"

namespace hrad {

void ExposedRadiosity::Update(const Hierarchy& hierarchy, const std::vector<glm::vec3>& element_radiosity,
                              ThreadPool& pool) {
  const size_t n = hierarchy.cluster_count();
  const bool first = polygons_.size() != n;
  if (first) polygons_.assign(n, {});
  values_.resize(n);
  inverse_mean_.resize(n);
  pool.ParallelFor(n, 256, [&](size_t begin, size_t end) {
    for (size_t c = begin; c < end; ++c) {
      const uint32_t cluster = static_cast<uint32_t>(c);
      const uint32_t count = std::min(hierarchy.sample_count(cluster), kSamples);
      std::array<uint32_t, kSamples>& polygons = polygons_[c];
      if (first)  // a descent of the tree a sample (Hierarchy::SamplePlaceOf): once
        for (uint32_t k = 0; k < count; ++k) polygons[k] = hierarchy.SamplePlaceOf(cluster, k).polygon;
      std::array<float, kSamples>& v = values_[c];
      v.fill(0.f);
      float sum = 0.f;
      for (uint32_t k = 0; k < count; ++k) {
        const glm::vec3 b = element_radiosity[polygons[k]];
        v[k] = b.x + b.y + b.z;
        sum += v[k];
      }
      inverse_mean_[c] = sum > 0.f ? static_cast<float>(count) / sum : 0.f;
    }
  });
}

}  // namespace hrad
