#include "solver/exposed_radiosity.h"

#include <algorithm>

#include "util/parallel.h"

namespace hrad {

void ExposedRadiosity::Update(const Hierarchy& hierarchy, const std::vector<glm::vec3>& element_radiosity,
                              ThreadPool& pool) {
  const size_t n = hierarchy.cluster_count();
  values_.resize(n);
  count_.resize(n);
  pool.ParallelFor(n, 256, [&](size_t begin, size_t end) {
    for (size_t c = begin; c < end; ++c) {
      const uint32_t cluster = static_cast<uint32_t>(c);
      const uint32_t count = std::min(hierarchy.sample_count(cluster), kSamples);
      std::array<float, kSamples>& v = values_[c];
      v.fill(0.f);
      for (uint32_t k = 0; k < count; ++k) {
        const glm::vec3 b = element_radiosity[hierarchy.SamplePlaceOf(cluster, k).polygon];
        v[k] = b.x + b.y + b.z;
      }
      count_[c] = static_cast<uint8_t>(count);
    }
  });
}

}  // namespace hrad
