#include "scene/spatial_order.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include <glm/common.hpp>

namespace hrad {

namespace {

// Orders `ids` by recursive median splits of their centroids along the
// longest axis of the centroids' bounds (ties by id), down to single ids.
void MedianSplitOrder(std::span<uint32_t> ids, const std::vector<glm::vec3>& centroids) {
  while (ids.size() > 1) {
    glm::vec3 lo(INFINITY), hi(-INFINITY);
    for (uint32_t p : ids) lo = glm::min(lo, centroids[p]), hi = glm::max(hi, centroids[p]);
    const glm::vec3 extent = hi - lo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    const size_t mid = ids.size() / 2;
    std::nth_element(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(mid), ids.end(), [&](uint32_t a, uint32_t b) {
      return centroids[a][axis] < centroids[b][axis] || (centroids[a][axis] == centroids[b][axis] && a < b);
    });
    MedianSplitOrder(ids.subspan(0, mid), centroids);
    ids = ids.subspan(mid);  // the second half in this frame: the depth stays log2(n)
  }
}

}  // namespace

void OrderPolygonsSpatially(Scene& scene) {
  const size_t n = scene.polygon_count();
  if (n < 2) return;
  std::vector<uint32_t> order(n);
  {
    std::vector<glm::vec3> centroids(n);
    for (size_t p = 0; p < n; ++p) {
      glm::vec3 sum(0.f);
      const int count = scene.VertexCount(p);
      for (int k = 0; k < count; ++k) sum += scene.positions[scene.polygons[p][static_cast<size_t>(k)]];
      centroids[p] = sum / static_cast<float>(count);
    }
    std::iota(order.begin(), order.end(), 0u);
    MedianSplitOrder(order, centroids);
  }
  // New polygon k is old polygon order[k]: the permutation applied in
  // place, cycle by cycle, each entry marked done by its top bit (polygon
  // ids are below 2^31: NodeId's top bit tells clusters).
  constexpr uint32_t kDone = 0x80000000u;
  for (size_t start = 0; start < n; ++start) {
    if (order[start] & kDone) continue;
    const PolygonIndices polygon = scene.polygons[start];
    const uint32_t material = scene.polygon_material[start];
    size_t k = start;
    for (;;) {
      const size_t from = order[k];
      order[k] |= kDone;
      if (from == start) break;
      scene.polygons[k] = scene.polygons[from];
      scene.polygon_material[k] = scene.polygon_material[from];
      k = from;
    }
    scene.polygons[k] = polygon;
    scene.polygon_material[k] = material;
  }
}

}  // namespace hrad
