#include "solver/texture_solution.h"

#include <mutex>
#include <vector>

#include "solver/texture_pager.h"

namespace hrad {

namespace {

class TextureSolution final : public Solution {
 public:
  TextureSolution(Hierarchy hierarchy, RadiosityTextures textures, std::vector<SimplifiedCluster> clusters,
                  std::vector<uint32_t> polygon_cluster, TexturePaging paging)
      : store_(std::move(paging.store)),
        hierarchy_(std::move(hierarchy)),
        textures_(std::move(textures)),
        clusters_(std::move(clusters)),
        polygon_cluster_(std::move(polygon_cluster)) {
    textures_.set_hierarchy(hierarchy_);
    textures_.ReleaseRootUnshot();
    hierarchy_.ReleaseClusters();
    hierarchy_.ReleaseSubdivision();
    if (store_)
      pager_ = std::make_unique<TexturePager>(textures_, store_->paged(), paging.cap_bytes, paging.mapped_bytes,
                                              EvictionPolicy::kLeastRecentlyUsed, 0.0);
  }

  glm::vec3 RadiosityAt(uint32_t polygon, float u, float v) const override {
    std::lock_guard<std::recursive_mutex> lock(mutex_);
    if (const SimplifiedCluster* c = ClusterOf(polygon)) return c->radiosity;
    const bool quad = hierarchy_.scene().IsQuad(polygon);
    ElementNode place = hierarchy_.element(polygon);
    place.first_child = kNoChild;
    TexelId t = RadiosityTextures::Root(polygon);
    while (!textures_.IsLeaf(t)) {
      const uint32_t k = Hierarchy::ChildAt(place, quad, u, v);
      place = Hierarchy::ChildPlacement(place, k, quad);
      t = textures_.Child(t, k);
    }
    return textures_.radiosity(t);
  }
  glm::vec3 RadiosityAtPoint(uint32_t polygon, glm::vec3 point) const override {
    const glm::vec2 uv = hierarchy_.ParamAt(polygon, point);
    return RadiosityAt(polygon, uv.x, uv.y);
  }
  void ForEachLeaf(const std::function<void(const LeafPatch&)>& visit) const override {
    std::lock_guard<std::recursive_mutex> lock(mutex_);
    const Scene& scene = hierarchy_.scene();
    std::vector<std::pair<TexelId, ElementNode>> stack;
    LeafPatch patch;
    for (uint32_t p = 0; p < scene.polygon_count(); ++p) {
      const bool quad = scene.IsQuad(p);
      const Material& m = scene.MaterialOf(p);
      ElementNode root = hierarchy_.element(p);
      root.first_child = kNoChild;
      stack.assign(1, {RadiosityTextures::Root(p), root});
      const SimplifiedCluster* cluster = ClusterOf(p);
      while (!stack.empty()) {
        const auto [t, place] = stack.back();
        stack.pop_back();
        if (!cluster && !textures_.IsLeaf(t)) {
          for (uint32_t k = 4; k-- > 0;)
            stack.push_back({textures_.Child(t, k), Hierarchy::ChildPlacement(place, k, quad)});
          continue;
        }
        std::array<glm::vec3, 4> c;
        const int n = hierarchy_.PlacementCorners(place, c);
        patch.polygon = p;
        patch.corners.assign(c.begin(), c.begin() + n);
        Hierarchy::PlacementParams(place, n == 4, patch.params);
        patch.radiosity = cluster ? cluster->radiosity : textures_.radiosity(t);
        // Irradiance is not kept (a temporary of the push): B = E + rho H,
        // with a simplified cluster's own mean reflectance (it holds no
        // emitter) for the polygons inside it.
        const glm::vec3 rho = cluster ? cluster->reflectance : m.reflectance;
        const glm::vec3 reflected = patch.radiosity - (cluster ? glm::vec3(0.f) : m.emission);
        patch.irradiance = glm::vec3(rho.x > 0.f ? reflected.x / rho.x : 0.f, rho.y > 0.f ? reflected.y / rho.y : 0.f,
                                     rho.z > 0.f ? reflected.z / rho.z : 0.f);
        patch.area = cluster ? hierarchy_.Area(p) : textures_.area(t);
        visit(patch);
      }
    }
  }

  void ForEachSimplifiedCluster(const std::function<void(const SimplifiedCluster&)>& visit) const override {
    for (const SimplifiedCluster& c : clusters_) visit(c);
  }

 private:
  const SimplifiedCluster* ClusterOf(uint32_t polygon) const {
    if (polygon >= polygon_cluster_.size() || polygon_cluster_[polygon] == kNoChild) return nullptr;
    return &clusters_[polygon_cluster_[polygon]];
  }

  // Destroyed in reverse: the pager leaves the textures before they and
  // the store go.
  std::unique_ptr<ScratchStore> store_;
  Hierarchy hierarchy_;
  RadiosityTextures textures_;
  std::vector<SimplifiedCluster> clusters_;
  std::vector<uint32_t> polygon_cluster_;
  std::unique_ptr<TexturePager> pager_;
  mutable std::recursive_mutex mutex_;
};

}  // namespace

std::unique_ptr<Solution> MakeTextureSolution(Hierarchy hierarchy, RadiosityTextures textures,
                                              std::vector<SimplifiedCluster> clusters,
                                              std::vector<uint32_t> polygon_cluster, TexturePaging paging) {
  return std::make_unique<TextureSolution>(std::move(hierarchy), std::move(textures), std::move(clusters),
                                           std::move(polygon_cluster), std::move(paging));
}

}  // namespace hrad
