#include "hierarchy/radiosity_texture.h"

#include "util/check.h"
#include "util/pool_growth.h"

namespace hrad {

RadiosityTextures::RadiosityTextures(const Hierarchy& hierarchy) {
  const Scene& scene = hierarchy.scene();
  const size_t n = scene.polygon_count();
  first_child_.assign(n, kNone);
  area_.resize(n);
  radiosity_.resize(n);
  for (uint32_t p = 0; p < n; ++p) {
    area_[p] = hierarchy.Area(p);
    radiosity_[p] = scene.MaterialOf(p).emission;
  }
  unshot_ = radiosity_;
  next_unshot_.assign(n, glm::vec3(0.f));
}

uint32_t RadiosityTextures::Split(uint32_t node, const std::array<float, 4>& areas) {
  HRAD_CHECK(IsLeaf(node));
  const glm::vec3 b = radiosity_[node], u = unshot_[node], nu = next_unshot_[node];
  if (!free_blocks_.empty()) {
    const uint32_t first = free_blocks_.back();
    free_blocks_.pop_back();
    for (uint32_t k = 0; k < 4; ++k) {
      first_child_[first + k] = kNone;
      area_[first + k] = areas[k];
      radiosity_[first + k] = b, unshot_[first + k] = u, next_unshot_[first + k] = nu;
    }
    first_child_[node] = first;
    return first;
  }
  const auto first = static_cast<uint32_t>(first_child_.size());
  // Grow by an eighth, not by doubling (capacities are what a budget holds).
  if (first + 4 > first_child_.capacity()) {
    const size_t cap = GrownCapacity(first_child_.capacity());
    first_child_.reserve(cap), area_.reserve(cap);
    radiosity_.reserve(cap), unshot_.reserve(cap), next_unshot_.reserve(cap);
  }
  for (uint32_t k = 0; k < 4; ++k) {
    first_child_.push_back(kNone);
    area_.push_back(areas[k]);
    radiosity_.push_back(b);
    unshot_.push_back(u);
    next_unshot_.push_back(nu);
  }
  first_child_[node] = first;
  return first;
}

void RadiosityTextures::Prune(uint32_t node) {
  const uint32_t first = first_child_[node];
  if (first == kNone) return;
  for (uint32_t k = 0; k < 4; ++k) Prune(first + k);
  first_child_[node] = kNone;
  free_blocks_.push_back(first);
}

void RadiosityTextures::Reflect(uint32_t node, glm::vec3 delta) {
  radiosity_[node] += delta;
  next_unshot_[node] = delta;
  if (first_child_[node] == kNone) return;
  for (uint32_t k = 0; k < 4; ++k) Reflect(first_child_[node] + k, delta);
}

size_t RadiosityTextures::SplitGrowthBytes() const {
  if (!free_blocks_.empty() || first_child_.size() + 4 <= first_child_.capacity()) return 0;
  return (GrownCapacity(first_child_.capacity()) - first_child_.capacity()) * kBytesPerNode;
}

size_t RadiosityTextures::bytes() const {
  return first_child_.capacity() * sizeof(uint32_t) + area_.capacity() * sizeof(float) +
         (radiosity_.capacity() + unshot_.capacity() + next_unshot_.capacity()) * sizeof(glm::vec3) +
         free_blocks_.capacity() * sizeof(uint32_t);
}

}  // namespace hrad
