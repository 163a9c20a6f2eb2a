// Small pieces both solvers use the same way.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/vec3.hpp>

#include "hierarchy/hierarchy.h"
#include "hrad/solver.h"
#include "solver/checkpointer.h"
#include "transport/transfer.h"
#include "util/max_channel.h"

namespace hrad {

// What one iteration changed at the leaves (largest channel of each): the
// largest change of a leaf's radiosity, the power of the changes (sum of
// area x |change|) and the power of the radiosity itself (sum of area x B).
struct LeafChange {
  double largest = 0.0, power = 0.0, total_power = 0.0;
  // The power the links delivered to the leaves' fronts (sum of area x
  // irradiance, per channel, before DeliveryScale).
  glm::dvec3 delivered{0.0};
};

// Energy conservation in aggregate (doc/solver.md, "No iteration delivers
// more than it sends"). The light an iteration's links deliver to the
// surfaces can be no more than the power they carry from their emitters
// (every emitter's light lands once at most: sum_i A_i F_ij <= A_j). Where
// the transfers deliver more (closed bright scenes, whose form factors are
// estimated above 1 in sum here and below it there), what is delivered is
// scaled down, per channel; where an iteration delivered no more than it
// sent, as in any open scene, the scale is 1 and the scene is solved
// exactly as without it.
//
// The standard solver's form: each iteration gathers the whole solution
// again, so the scale of the iteration before, min(1, sent / delivered),
// is exact once the iterations have settled.
inline glm::vec3 DeliveryScale(const glm::dvec3& sent, const glm::dvec3& delivered) {
  glm::vec3 scale(1.f);
  for (int c = 0; c < 3; ++c)
    if (delivered[c] > sent[c] && delivered[c] > 0.0) scale[c] = static_cast<float>(sent[c] / delivered[c]);
  return scale;
}

// The shooting solver's form: each shot adds to the radiosity for good, and
// what a shot delivers is known only once it is over. So the bound is kept
// over the solve: a shot's scale is predicted from the shot before's ratio
// of delivered to sent, so as to bring what all shots delivered down to
// what they sent. Light delivered in excess at one shot and light withheld
// at a later one add the same rho / (1 - rho) times themselves to the
// radiosity to come, so the paid-back solve holds the light a conserving
// one would. A shot that delivered less than it sent is credited: in a
// closed room the first shot, from a small light, delivered 5% less than
// it sent and the later ones more, and a bound per shot left the room
// 1.4% dark (bright room at 0.95, shooting; over the solve: -0.2%). In an
// open scene the credit only grows, and the scale stays 1.
struct ShotDelivery {
  static constexpr float kLeastScale = 0.5f;  // no shot is cut by more
  glm::dvec3 ratio{0.0};  // the last shot's delivered / sent before its scale (0: none yet)
  // Over the solve: delivered (after the scales) less sent, W a channel;
  // negative where less was delivered.
  glm::dvec3 owed{0.0};
  glm::vec3 scale{1.f};   // this shot's
  float least = 1.f;      // the least of the solve's scales
  // Before a shot that sends `sent` (W a channel): sets `scale`.
  void Begin(const glm::dvec3& sent);
  // After it: what it delivered, before the scale.
  void End(const glm::dvec3& sent, const glm::dvec3& delivered);
  template <class Ar>
  void Archive(Ar& ar) {
    ar(ratio);
    ar(owed);
    ar(scale);
    ar(least);
  }
};

// The stopping rule both solvers share. An iteration's change is measured
// as power (HRC: the sum over leaves of area x |change of B|; shooting: the
// power it shot), and what is still to come is that change continued as a
// geometric series: change x r / (1 - r). Each iteration the changes are
// the last ones reflected once more, so r is the operator's contraction,
// measured as the ratio of successive changes; it is the larger of the
// last two ratios, since refinement changes the operator between
// iterations and one ratio taken across a refinement can be low. Power,
// not the largest change of one leaf: that falls from the light's own
// peak while most of the light is still to come, and scaled by the largest
// radiosity (the light's) it stopped a bright room 5.5% short (issue 15).
// Updates run.previous, run.previous_ratio and run.rising; returns HUGE_VAL
// until two ratios are known, and while the changes do not fall.
double RemainingChange(RunProgress& run, double change);

// Iterations in a row whose change did not fall that make a solve
// diverging: a spectral radius of at least 1, which a closed scene of
// reflectance near 1 reaches with transfers that gain energy (form-factor
// sums above 1: issue 15). It stops, not converged (SolveStats::diverged),
// instead of running to the iteration limit with a result that grows
// without bound.
inline constexpr int32_t kDivergingAfter = 10;
inline bool Diverging(const RunProgress& run) { return run.rising >= kDivergingAfter; }

// The most light any solution of `scene` can hold, as power (sum of area x
// B, largest channel): the bound of EnergyFigures::bound_excess, (emitted power) /
// (1 - rho_max). HUGE_VAL where a channel that emits has rho_max >= 1.
double EnergyBoundPower(const Scene& scene);

// A solve whose light (sum over leaves of area x the largest channel of B)
// passes kRunawayFactor x EnergyBoundPower holds half again as much as any
// scene can: its transfers gain energy past doubt, and at reflectance near
// 1 the shooting solver would go on gaining for thousands of iterations
// (furnace 0.99: each shot returning about 0.995 of the last, +489% after
// 2,000). It is ended as diverging at once (run.rising set to
// kDivergingAfter, so that a checkpoint keeps the verdict). The largest
// channel leaf by leaf can only overstate a coloured scene's light against
// the bound's largest channel, and by far less than half again unless every
// surface is bright in every channel, that is, grey.
inline constexpr double kRunawayFactor = 1.5;
inline void NoteRunaway(RunProgress& run, double held_power, double bound_power) {
  if (held_power > kRunawayFactor * bound_power) run.rising = std::max(run.rising, kDivergingAfter);
}

// The figures of a solution's light, in one pass over its leaves (a paged
// solution reads its chunks back for it).
//
// bound_excess: how far its power exceeds what any scene can hold, per
// channel. B = E + rho H and what arrives is at most what leaves (H's
// power at most B's), so the sum of area x B is at most (emitted power) /
// (1 - rho_max), with equality only in a closed scene of one reflectance.
// The largest channel's sum over that bound, minus 1 (0 where the bound
// holds or nothing is emitted): a proven energy gain, whatever the scene.
//
// absorbed_fraction: the power its surfaces absorb (sum of area x (1 -
// rho) x H over the leaves) over the power they emit, the three channels
// summed (0 where nothing is emitted). In a closed scene that must be 1
// but for what lands on polygons' backs; in an open one it is below 1 by
// what escapes. The halls (closed) absorbed 0.943 (SH) and 0.890 (MH)
// before near clusters were refined, 0.971 and 0.938 now (standard solver;
// doc/solver.md, "Where a cluster's light goes").
struct EnergyFigures {
  double bound_excess = 0.0;
  double absorbed_fraction = 0.0;
};
EnergyFigures MeasureEnergy(const Scene& scene, const Solution& solution);

// The area-weighted mean radiosity at that bound, per channel: (emitted
// power) / ((1 - rho_max) x area). Exact for a closed scene of one
// reflectance (the furnace, the bright room); 0 where rho_max is 1.
glm::dvec3 BoundMeanRadiosity(const Scene& scene);

// The report of the iteration `run` has just completed: its figures, the
// links and rays so far, and the store's (with a checkpointer). The solver
// adds what only it knows (links refined, resident bytes).
IterationReport MakeIterationReport(const RunProgress& run, uint64_t links, uint64_t rays,
                                    const Checkpointer* checkpointer);

// The transfer settings a solve's options ask for.
TransferOptions MakeTransferOptions(const SolverOptions& options);

// Largest channel of the power the scene emits (W): the scale of epsilon.
double EmittedPower(const Scene& scene);

// The smallest element a solver may make. The refinement oracle decides how
// far to subdivide; this floor only bounds it where the oracle never stops
// (a kernel that is singular at a contact). It follows each link's
// neighbourhood and each polygon, not the scene's bounds, so that a room is
// subdivided as it would be alone however large the hall around it
// (doc/solver.md, "The smallest element"):
//  - neighbourhood: no element below kNeighbourhoodShare x the squared
//    diagonal of the smallest cluster holding both ends of the link it is
//    split for (Hierarchy::CommonCluster, as SolverOptions::local_epsilon).
//    This was the whole rule with the root for every link (1e-4 x the
//    bounding diagonal squared), and it still is in a lone room, where most
//    links' ends meet only at the root; in a hall a room's links meet in
//    the room's clusters. Finer than that, elements beside a shared edge
//    gain light (constant elements): with no such floor the furnace at 0.99
//    held +49% instead of +17.5%, and the Cornell box at 1e-5 had 10% more
//    RMS error;
//  - depth: no element below its polygon's area x 4^-max_depth
//    (SolverOptions::max_subdivision_depth; <= 0: no depth limit);
//  - area: no element below SolverOptions::min_element_area, or where that is
//    <= 0, below the visibility offset squared: an occlusion ray's ends move
//    by the offset, so a finer element's rays start beside it. (The offset
//    follows the scene's bounds, 1e-5 x the diagonal: this floor is 1e-10 x
//    the diagonal squared, far below what the depth limit lets through in a
//    room, 1e-3 of the old 1e-4 x diagonal^2 in a 60 m hall.)
// Squared distance of two points, in double.
inline double Distance2(glm::vec3 a, glm::vec3 b) {
  const double x = static_cast<double>(a.x - b.x), y = static_cast<double>(a.y - b.y), z = static_cast<double>(a.z - b.z);
  return x * x + y * y + z * z;
}

class ElementFloor {
 public:
  ElementFloor() = default;
  ElementFloor(const SolverOptions& options, float visibility_offset);
  static constexpr double kNeighbourhoodShare = 1e-4;
  // Whether splitting element `e`, for a link whose ends' smallest common
  // cluster is `common`, keeps its four children on or above the floor.
  bool AllowsSplit(const Hierarchy& hierarchy, uint32_t e, uint32_t common) const {
    const double child = 0.25 * static_cast<double>(hierarchy.Area(e));
    const ClusterNode& c = hierarchy.cluster(common);
    const double diagonal2 = Distance2(c.lo, c.hi);
    return child >= min_area_ && child >= kNeighbourhoodShare * diagonal2 &&
           child >= depth_factor_ * static_cast<double>(hierarchy.Area(hierarchy.polygon_of(e)));
  }
  double min_area() const { return min_area_; }

 private:
  double min_area_ = 0.0;      // m^2
  double depth_factor_ = 0.0;  // 4^-max_depth, 0 for no depth limit
};

}  // namespace hrad
