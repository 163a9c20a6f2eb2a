// A Solution with given leaves, for the writer's tests.
#pragma once

#include <functional>
#include <utility>
#include <vector>

#include "hrad/solver.h"

namespace hrad {

class FakeSolution final : public Solution {
 public:
  explicit FakeSolution(std::vector<LeafPatch> leaves) : leaves_(std::move(leaves)) {}
  glm::vec3 RadiosityAt(uint32_t, float, float) const override { return glm::vec3(0.f); }
  glm::vec3 RadiosityAtPoint(uint32_t, glm::vec3) const override { return glm::vec3(0.f); }
  void ForEachLeaf(const std::function<void(const LeafPatch&)>& visit) const override {
    for (const LeafPatch& l : leaves_) visit(l);
  }

 private:
  std::vector<LeafPatch> leaves_;
};

}  // namespace hrad
