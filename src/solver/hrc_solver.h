// The standard solver: BFA hierarchical radiosity with clustering, gathering,
// every link stored (the paper's reference, its Table 1). Each iteration runs
// three traversals: refine the links against the current radiosity, gather
// across them, and push-pull the gathered irradiance through the hierarchy.
// Jacobi: every link reads last iteration's radiosity. Gauss-Seidel: links to
// surfaces are gathered during the push, element by element, from the
// radiosity already updated in this sweep (links to clusters stay Jacobi).
#pragma once

#include <memory>
#include <vector>

#include "hierarchy/hierarchy.h"
#include "hrad/solver.h"
#include "solver/radiosity_state.h"
#include "transport/link.h"
#include "transport/transfer.h"
#include "visibility/visibility.h"

namespace hrad {

class HrcSolver {
 public:
  // REQUIRES: scene validated; scene and visibility outlive the solver.
  HrcSolver(const Scene& scene, const Visibility& visibility, const SolverOptions& options);

  // Runs iterations until converged or the iteration limit.
  void Run(SolveStats& stats, const SolveCallbacks& callbacks);

  const Hierarchy& hierarchy() const { return hierarchy_; }
  const RadiosityState& state() const { return state_; }
  const std::vector<Link>& links() const { return links_; }
  // Moves the results out (for the Solution object).
  Hierarchy TakeHierarchy() { return std::move(hierarchy_); }
  RadiosityState TakeState() { return std::move(state_); }

  // The three traversals, public for tests.
  uint64_t Refine();       // returns the number of links refined
  void Gather();
  double PushPull();       // returns the largest change of a leaf's radiosity

 private:
  void RefineLink(NodeId receiver, NodeId emitter, const Transfer& transfer, std::vector<Link>& out,
                  uint64_t& refined);
  bool Splittable(NodeId node) const;
  glm::vec3 NodeRadiosity(NodeId node) const;
  glm::vec3 PushPullNode(NodeId node, std::vector<DirectionalIrradiance>& dirs, double& max_delta);
  glm::vec3 PushPullElement(uint32_t element, glm::vec3 irradiance_above, double& max_delta);
  void Pull();

  const Scene& scene_;
  SolverOptions options_;
  Hierarchy hierarchy_;
  TransferEvaluator transfer_;
  RadiosityState state_;
  std::vector<Link> links_;  // sorted by receiver id after Refine()
  std::vector<uint32_t> element_link_first_;  // element e's links: [first[e], first[e + 1])
  double epsilon_watts_ = 0.0;  // absolute BFA threshold
  double min_area_ = 0.0;
  uint64_t rays_ = 0;
};

}  // namespace hrad
