// A Solution with given leaves, for the writer's tests.
#pragma once

#include <functional>
#include <utility>
#include <vector>

#include "hrad/solver.h"

namespace hrad {

class FakeSolution final : public Solution {
 public:
  // `keeps_near_field`: what KeepsNearField says (the leaves' irradiance
  // less their direct light is then far light).
  // `everywhere`: what RadiosityAt and RadiosityAtPoint give (the leaves
  // are not looked up).
  explicit FakeSolution(std::vector<LeafPatch> leaves, bool keeps_near_field = false,
                        glm::vec3 everywhere = glm::vec3(0.f))
      : leaves_(std::move(leaves)), keeps_near_field_(keeps_near_field), everywhere_(everywhere) {}
  bool KeepsNearField() const override { return keeps_near_field_; }
  glm::vec3 RadiosityAt(uint32_t, float, float) const override { return everywhere_; }
  glm::vec3 RadiosityAtPoint(uint32_t, glm::vec3) const override { return everywhere_; }
  void ForEachLeaf(const std::function<void(const LeafPatch&)>& visit) const override {
    for (const LeafPatch& l : leaves_) visit(l);
  }

 private:
  std::vector<LeafPatch> leaves_;
  bool keeps_near_field_;
  glm::vec3 everywhere_;
};

}  // namespace hrad
