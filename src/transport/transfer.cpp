#include "transport/transfer.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "hierarchy/cluster_sample_cache.h"
#include "transport/solid_angle_sampling.h"
#include "util/random.h"

namespace hrad {

namespace {

constexpr int kMaxVisibilitySamples = 64;

// The centre-to-centre kernel of a link with a cluster at either end is
// trusted only where the centres are at least this many times the sum of
// the two bounding radii apart; nearer, the link must be refined. The
// kernel takes 1/d^2 at the centres for the mean of 1/r^2 over the two
// nodes' contents, which is larger (the mean of a convex function), and so
// coarse links between neighbouring clusters take less light than passes:
// at 1 (bounding spheres merely apart) the closed SH hall absorbed 0.943 of
// the emitted light at the defaults and MH 0.890. At 1.5: SH 0.960, MH's
// mean error -13.9% -> -10.0% and RMS 0.273 -> 0.255 in 1.27x the time,
// where epsilon 1.2e-4 in the same time gave -12.0% and 0.261; at 2, -7.2%
// and 0.249 in 1.70x (doc/solver.md, "Near clusters").
constexpr float kClusterSeparation = 1.5f;

std::span<const glm::vec3> Span(const std::array<glm::vec3, 4>& c, int n) {
  return {c.data(), static_cast<size_t>(n)};
}

// Per pair of nodes: clusters by id, elements by place (Hierarchy::PlaceKey),
// so that an element subdivided again after a collapse draws the same rays.
uint64_t PairSeed(const Hierarchy& h, uint64_t seed, NodeId a, NodeId b) {
  auto key = [&](NodeId n) { return n.is_cluster() ? static_cast<uint64_t>(n.raw()) : h.PlaceKey(n.index()); };
  return Rng(seed ^ key(a) ^ Rng(key(b) + 0x9E3779B97F4A7C15ull).Next()).Next();
}

// Spread of the point form factor over the receiver: max - min over its
// corners (moved a tenth of the way to the centroid, off shared edges where
// the kernel is singular) and its centroid, and the area average `ff`.
double PointSpread(std::span<const glm::vec3> receiver, std::span<const glm::vec3> emitter, double ff) {
  const glm::dvec3 n(geometry::Normal(receiver));
  const glm::dvec3 c(geometry::Centroid(receiver));
  double lo = ff, hi = ff;
  auto sample = [&](const glm::dvec3& x) {
    const double f = transport::PointToPolygonFormFactor(x, n, emitter);
    lo = std::min(lo, f), hi = std::max(hi, f);
  };
  sample(c);
  for (const glm::vec3& p : receiver) sample(c + 0.9 * (glm::dvec3(p) - c));
  return hi - lo;
}

}  // namespace

void TransferEvaluator::SamplePoints(NodeId node, NodeId other, uint64_t seed, std::span<glm::vec3> out,
                                     std::span<glm::vec3> normals, std::span<uint8_t> sample_index) const {
  const glm::vec3 toward = hierarchy_.Center(other);
  // Each point leaves its surface by the visibility offset along its normal
  // (to the side that faces `other`), not only along the segment as
  // Visibility does: a segment between two points of one plane (the
  // ceilings or back walls of boxes in a row, the floors of rooms in a
  // hall) otherwise runs in that plane and slips past the edges of the
  // walls that stand on it. Measured: four closed boxes side by side, 67 of
  // their cluster pairs saw each other (visibility 0.25 to 0.75), and dark
  // boxes were lit at 1.7e-5 of the lit one.
  const float lift = visibility_ != nullptr ? visibility_->offset() : 0.f;
  if (node.is_cluster()) {
    // The cluster's representative points on surfaces that face `toward`:
    // a back-facing surface receives nothing by its cosine already, and
    // counting its self-shadowed samples as occluded would darken the
    // front-facing ones (energy loss at every box-shaped cluster).
    // The samples are made on demand (Hierarchy::Samples), the first ones
    // kept in this thread's cache (ClusterSampleCache); any past those one
    // by one.
    const uint32_t count = hierarchy_.sample_count(node.index());
    std::array<ClusterSample, 64> drawn;  // without the cache: the first 64 at once, as before it
    const std::span<const ClusterSample> samples =
        sample_cache_slots_ > 0 ? ClusterSampleCache::Get(hierarchy_, node.index(), sample_cache_slots_)
                                : std::span<const ClusterSample>(drawn.data(), hierarchy_.Samples(node.index(), drawn));
    std::array<ClusterSample, 64> facing;
    std::array<uint8_t, 64> facing_index;
    uint32_t n_facing = 0;
    for (uint32_t i = 0; i < count && n_facing < facing.size(); ++i) {
      const ClusterSample s = i < samples.size() ? samples[i] : hierarchy_.Sample(node.index(), i);
      if (glm::dot(s.normal, toward - s.point) > 0.f) {
        facing_index[n_facing] = static_cast<uint8_t>(i);
        facing[n_facing++] = {s.point + lift * s.normal, s.normal};
      }
    }
    if (n_facing == 0) {
      std::fill(out.begin(), out.end(), hierarchy_.Center(node));
      std::fill(normals.begin(), normals.end(), glm::vec3(0.f));
      std::fill(sample_index.begin(), sample_index.end(), kNoSample);
      return;
    }
    // A seed-dependent rotation, so that pairs of clusters do not always
    // pair the same points.
    const uint32_t start = Rng(seed).Below(n_facing);
    for (size_t i = 0; i < out.size(); ++i) {
      const ClusterSample& s = facing[(start + i) % n_facing];
      out[i] = s.point, normals[i] = s.normal;
      if (i < sample_index.size()) sample_index[i] = facing_index[(start + i) % n_facing];
    }
    return;
  }
  std::fill(sample_index.begin(), sample_index.end(), kNoSample);
  std::array<glm::vec3, 4> c;
  int n = hierarchy_.Corners(node.index(), c);
  if (!other.is_cluster()) {
    // Only the part in front of the other surface exchanges light (the form
    // factor clips the rest away): sample there, or rays from the part of a
    // floor element behind a box face would count as occlusion what the
    // form factor already left out.
    std::array<glm::vec3, 4> oc;
    hierarchy_.Corners(other.index(), oc);
    const glm::vec3 on = hierarchy_.Normal(other.index());
    // Stratified points, with each one behind the other's plane redrawn
    // (a few tries) anywhere on the polygon.
    transport::StratifiedPoints(Span(c, n), seed, out);
    for (size_t i = 0; i < out.size(); ++i)
      for (uint64_t attempt = 1; attempt <= 8 && !(glm::dot(on, out[i] - oc[0]) > 0.f); ++attempt)
        transport::StratifiedPoints(Span(c, n), seed + 0x9E3779B97F4A7C15ull * (i * 8 + attempt), out.subspan(i, 1));
  } else {
    transport::StratifiedPoints(Span(c, n), seed, out);
  }
  const glm::vec3 normal = hierarchy_.Normal(node.index());
  for (glm::vec3& p : out) p += lift * normal;
  std::fill(normals.begin(), normals.end(), normal);
}

float TransferEvaluator::SurfaceVisibility(uint32_t receiver, uint32_t emitter, uint64_t seed, int n,
                                           uint32_t* rays) const {
  // The visibility a form factor needs is the mean of V weighted by the
  // kernel G over both ends. Each ray's ends are drawn so that pairs come
  // about in proportion to G, and the estimate is nearly the plain fraction
  // of rays unblocked (solid_angle_sampling.h says why this matters):
  // - the receiver's end: kCandidates x n points stratified by area over
  //   its part in front of the emitter (SamplePoints), each with its exact
  //   point form factor F(x) to the emitter, of which n are chosen in
  //   proportion to F by systematic resampling (n points weighted by their
  //   F leave a ratio of few weights: on the one-room hall's strongest
  //   pairs 5.2% low at four rays, resampled from 16 2.6%, from 64 0.9% at
  //   1.2x the time of a default solve of the SH hall; bench/visibility_bias);
  // - the emitter's end: drawn from each chosen x by solid angle with
  //   stratified (u1, u2) in a shuffled order, and kept with probability
  //   cos_r (below); where the emitter is too small for its distance to be
  //   drawn so, an area point of it.
  // Each ray's weight is near 1 (an area point's: G A_E / F(x)), and the
  // visibility their ratio sum w_i V_i / sum w_i. On two large polygons
  // meeting at an edge four rays drawn by area at both ends found the
  // plain fraction of unblocked pairs instead of the kernel's (TransferTest.
  // ALinksVisibilityIsUnbiasedWhereTheKernelIsConcentrated): coarse links
  // lost light (doc/solver.md, "A link's visibility rays").
  constexpr size_t kCandidates = 4;
  const size_t count_n = static_cast<size_t>(n);
  const NodeId r = NodeId::Element(receiver), e = NodeId::Element(emitter);
  const size_t count_c = std::min<size_t>(kCandidates * count_n, kMaxVisibilitySamples);
  std::array<glm::vec3, kMaxVisibilitySamples> candidates, to, candidate_normal, to_normal;
  SamplePoints(r, e, seed, std::span(candidates.data(), count_c), std::span(candidate_normal.data(), count_c));
  bool area_points = false;  // `to`, drawn where a ray first needs one (an emitter too small to draw by solid angle)
  std::array<glm::vec3, 4> ce;
  const int corners_e = hierarchy_.Corners(emitter, ce);
  const std::span<const glm::vec3> emitter_polygon = Span(ce, corners_e);
  const glm::vec3 nr = hierarchy_.Normal(receiver), ne = hierarchy_.Normal(emitter);
  const float area_e = hierarchy_.Area(emitter);
  const float lift = visibility_->offset();
  std::array<glm::dvec3, kMaxVisibilitySamples> xs;
  std::array<double, kMaxVisibilitySamples> point_ff;
  for (size_t j = 0; j < count_c; ++j) xs[j] = glm::dvec3(candidates[j]);
  transport::PointToPolygonFormFactors(std::span(xs.data(), count_c), glm::dvec3(nr), emitter_polygon,
                                       std::span(point_ff.data(), count_c));
  double ff_sum = 0.0;
  for (size_t j = 0; j < count_c; ++j) ff_sum += point_ff[j];
  Rng rng(seed + 2);
  // The chosen candidates: systematic resampling in proportion to F (all
  // of them, each weighted by its F, where there are no more than n, as at
  // 64 rays, or where none sees the emitter).
  std::array<size_t, kMaxVisibilitySamples> chosen;
  const bool resampled = count_c > count_n && ff_sum > 0.0;
  if (resampled) {
    const double step = ff_sum / static_cast<double>(count_n);
    double target = rng.UniformDouble() * step, running = 0.0;
    size_t j = 0;
    for (size_t i = 0; i < count_n; ++i, target += step) {
      while (j + 1 < count_c && running + point_ff[j] <= target) running += point_ff[j++];
      chosen[i] = j;
    }
  } else {
    for (size_t i = 0; i < count_n; ++i) chosen[i] = i;
  }
  // The emitter's strata: a jittered grid of n cells, in a shuffled order.
  std::array<glm::dvec2, kMaxVisibilitySamples> strata;
  transport::StratifiedSquare(rng, std::span(strata.data(), count_n));
  for (size_t i = count_n; i-- > 1;) std::swap(strata[i], strata[rng.Below(static_cast<uint32_t>(i + 1))]);
  std::array<Segment, kMaxVisibilitySamples> segments;
  std::array<double, kMaxVisibilitySamples> weight;
  for (size_t i = 0; i < count_n; ++i) {
    const glm::dvec3& x = xs[chosen[i]];
    const double f = point_ff[chosen[i]];
    // By solid angle, kept with probability cos_r: a kept point is drawn
    // in proportion to cos_r x solid angle, the point form factor's own
    // measure, and counts 1. (Weighting solid-angle draws by cos_r instead
    // left a ratio of weights that favours the directions the receiver sees
    // at a slant: a wall above a floor blocked far out got 0.750 against
    // the exact 0.731.) A grazing pair that keeps none of kTries draws
    // takes its last with the weight cos_r x solid angle / (pi F).
    constexpr int kTries = 32;
    const transport::SolidAngleSampler sampler(x, emitter_polygon);
    transport::SolidAngleSample sample;
    glm::vec3 y;
    double w = 0.0;
    if (sampler.Sample(strata[i].x, strata[i].y, &sample)) {
      double cos_r = std::max(0.0, glm::dot(glm::dvec3(nr), sample.direction));
      bool kept = rng.UniformDouble() < cos_r;
      for (int attempt = 1; attempt < kTries && !kept; ++attempt) {
        transport::SolidAngleSample again;
        if (!sampler.Sample(rng.UniformDouble(), rng.UniformDouble(), &again)) break;
        sample = again;
        cos_r = std::max(0.0, glm::dot(glm::dvec3(nr), sample.direction));
        kept = rng.UniformDouble() < cos_r;
      }
      y = glm::vec3(sample.point) + lift * ne;
      w = kept ? f : cos_r * sampler.solid_angle() / M_PI;
    } else {
      if (!area_points) {
        SamplePoints(e, r, seed + 1, std::span(to.data(), count_n), std::span(to_normal.data(), count_n));
        area_points = true;
      }
      y = to[i];
      const glm::dvec3 d = glm::dvec3(y) - x;
      const double r2 = glm::dot(d, d);
      if (r2 > 0.0) {
        const double cos_r = std::max(0.0, glm::dot(glm::dvec3(nr), d)), cos_e = std::max(0.0, -glm::dot(glm::dvec3(ne), d));
        w = cos_r * cos_e / (r2 * r2) * static_cast<double>(area_e) / M_PI;
      }
    }
    // One-sided: nothing leaves the emitter towards a point behind it.
    if (!(glm::dot(glm::dvec3(ne), x - glm::dvec3(ce[0])) > 0.0)) w = 0.0;
    segments[i] = {candidates[chosen[i]], y};
    weight[i] = resampled ? w / f : w;  // unresampled: F itself where kept
  }
  std::array<uint8_t, kMaxVisibilitySamples> visible{};
  visibility_->TestSegmentsSerial(std::span(segments.data(), count_n), std::span(visible.data(), count_n));
  *rays += static_cast<uint32_t>(n);
  double weight_sum = 0.0, visible_sum = 0.0;
  int count = 0;
  for (size_t i = 0; i < count_n; ++i) {
    weight_sum += weight[i];
    visible_sum += weight[i] * visible[i];
    count += visible[i];
  }
  if (weight_sum > 0.0) return static_cast<float>(visible_sum / weight_sum);
  return static_cast<float>(count) / static_cast<float>(n);
}

float TransferEvaluator::Visibility(NodeId receiver, NodeId emitter, uint32_t* rays, SeenSamples* seen) const {
  const int n = std::min(options_.visibility_samples, kMaxVisibilitySamples);
  if (visibility_ == nullptr || n <= 0) return 1.f;
  const uint64_t seed = PairSeed(hierarchy_, options_.seed, receiver, emitter);
  // Two surfaces near for their size (either's radius at least a quarter
  // of the distance between their centres), where the kernel varies most
  // over the pair: their own estimate. Farther apart their points are at
  // least twice the larger radius apart, the kernel varies less, and the
  // kernel-weighted pairs drawn by area below cost less (SurfaceVisibility
  // for every surface pair made a default solve of the SH hall 1.38x
  // slower than before it, for the near ones 1.25x, with the same light:
  // absorbed 0.978 and 0.977).
  if (!receiver.is_cluster() && !emitter.is_cluster()) {
    const float separation = glm::length(hierarchy_.Center(receiver) - hierarchy_.Center(emitter));
    if (4.f * std::max(hierarchy_.Radius(receiver), hierarchy_.Radius(emitter)) >= separation)
      return SurfaceVisibility(receiver.index(), emitter.index(), seed, n, rays);
  }
  std::array<glm::vec3, kMaxVisibilitySamples> from, to, from_normal, to_normal;
  std::array<uint8_t, kMaxVisibilitySamples> from_index, to_index;  // a cluster's sample each point is
  const size_t count_n = static_cast<size_t>(n);
  SamplePoints(receiver, emitter, seed, std::span(from.data(), count_n), std::span(from_normal.data(), count_n),
               std::span(from_index.data(), count_n));
  SamplePoints(emitter, receiver, seed + 1, std::span(to.data(), count_n), std::span(to_normal.data(), count_n),
               std::span(to_index.data(), count_n));
  // Pair receiver sample i with a shuffled emitter sample so that strata
  // are not correlated between the two ends.
  Rng shuffle(seed + 2);
  for (int i = n - 1; i > 0; --i) {
    const size_t j = shuffle.Below(static_cast<uint32_t>(i + 1));
    std::swap(to[static_cast<size_t>(i)], to[j]);
    std::swap(to_normal[static_cast<size_t>(i)], to_normal[j]);
    std::swap(to_index[static_cast<size_t>(i)], to_index[j]);
  }
  std::array<Segment, kMaxVisibilitySamples> segments;
  for (int i = 0; i < n; ++i) segments[static_cast<size_t>(i)] = {from[static_cast<size_t>(i)], to[static_cast<size_t>(i)]};
  std::array<uint8_t, kMaxVisibilitySamples> visible{};
  visibility_->TestSegmentsSerial(std::span(segments.data(), static_cast<size_t>(n)),
                                  std::span(visible.data(), static_cast<size_t>(n)));
  *rays += static_cast<uint32_t>(n);
  // Kernel-weighted visibility: each segment counts by its point-to-point
  // kernel cos_r cos_e / r^2 (regularised by the sample spacing; at a
  // cluster's end the cosine of the surface its sample lies on), so that
  // the estimate tends to the integral of G V over G, the visibility the
  // form factor needs, rather than the fraction of uniformly drawn pairs
  // (Cornell box, opening to back wall, 10^4 pairs: 0.545 against 0.517).
  const float spacing = (hierarchy_.NodeArea(receiver) + hierarchy_.NodeArea(emitter)) / (4.f * static_cast<float>(n));
  double weight_sum = 0.0, visible_sum = 0.0;
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const size_t k = static_cast<size_t>(i);
    const glm::vec3 d = to[k] - from[k];
    const float r2 = glm::dot(d, d);
    const float inv_r = r2 > 0.f ? 1.f / std::sqrt(r2) : 0.f;
    // A cluster's sample counts by the cosine of its own surface too (1
    // where a cluster has no facing sample and its centre stands in).
    const float cr = from_normal[k] == glm::vec3(0.f) ? 1.f : std::max(0.f, glm::dot(from_normal[k], d) * inv_r);
    const float ce = to_normal[k] == glm::vec3(0.f) ? 1.f : std::max(0.f, -glm::dot(to_normal[k], d) * inv_r);
    const double w = static_cast<double>(cr * ce / (r2 + spacing));
    weight_sum += w;
    visible_sum += w * visible[k];
    count += visible[k];
    // The cluster samples this unblocked ray left from or reached.
    if (seen != nullptr && visible[k] && w > 0.0) {
      if (from_index[k] < Transfer::kSeenSamples) seen->receiver |= static_cast<uint8_t>(1u << from_index[k]);
      if (to_index[k] < Transfer::kSeenSamples) seen->emitter |= static_cast<uint8_t>(1u << to_index[k]);
    }
  }
  if (weight_sum > 0.0) return static_cast<float>(visible_sum / weight_sum);
  return static_cast<float>(count) / static_cast<float>(n);
}

float TransferEvaluator::ClusterKernel(NodeId receiver, NodeId emitter, bool* must_refine) const {
  // Point-to-disk between the centres, a cluster seen as a disk of its
  // projected area towards the other end (Hierarchy::ProjectedArea: A/4,
  // or in the directional model a flat cluster's A cos; doc/solver.md,
  // "Where a cluster's light goes").
  const glm::vec3 cr = hierarchy_.Center(receiver), ce = hierarchy_.Center(emitter);
  const float rr = hierarchy_.Radius(receiver), re = hierarchy_.Radius(emitter);
  const glm::vec3 d = ce - cr;
  const float dist2 = glm::dot(d, d);
  const float dist = std::sqrt(dist2);
  if (dist <= kClusterSeparation * (rr + re)) *must_refine = true;  // the centre-to-centre model does not hold
  const glm::vec3 w = dist > 0.f ? d / dist : glm::vec3(0.f, 0.f, 1.f);

  float projected_emitter = 0.f;
  if (emitter.is_cluster()) {
    projected_emitter = hierarchy_.ProjectedArea(emitter.index(), -w);
  } else {
    const glm::vec3 ne = hierarchy_.Normal(emitter.index());
    projected_emitter = hierarchy_.NodeArea(emitter) * std::max(0.f, -glm::dot(ne, w));
    if (std::abs(glm::dot(ne, cr - ce)) < rr) *must_refine = true;  // the receiver straddles the emitter's plane
  }
  float cos_r = 1.f;
  if (!receiver.is_cluster()) {
    const glm::vec3 nr = hierarchy_.Normal(receiver.index());
    cos_r = std::max(0.f, glm::dot(nr, w));
    if (std::abs(glm::dot(nr, ce - cr)) < re) *must_refine = true;  // the emitter straddles the receiver's plane
  }
  // Coincident centres with an emitter seen edge-on: nothing (0/0 before;
  // the link is must_refine then, its centres being closer than its radii).
  const float denominator = static_cast<float>(M_PI) * dist2 + projected_emitter;
  return denominator > 0.f ? cos_r * projected_emitter / denominator : 0.f;
}

float TransferEvaluator::Unoccluded(NodeId receiver, NodeId emitter) const {
  if (receiver.is_cluster() || emitter.is_cluster()) {
    bool must_refine = false;
    return ClusterKernel(receiver, emitter, &must_refine);
  }
  const double ff = SurfaceFormFactor(receiver.index(), emitter.index()).value;
  return ff > 0.0 ? static_cast<float>(ff) : 0.f;
}

bool TransferEvaluator::FacesAway(uint32_t receiver, uint32_t emitter) const {
  if (hierarchy_.element(receiver).polygon == hierarchy_.element(emitter).polygon) return true;
  std::array<glm::vec3, 4> cr, ce;
  const int nr = hierarchy_.Corners(receiver, cr), ne = hierarchy_.Corners(emitter, ce);
  return transport::FacesAway(Span(cr, nr), Span(ce, ne));
}

transport::FormFactorResult TransferEvaluator::SurfaceFormFactor(uint32_t receiver, uint32_t emitter) const {
  if (hierarchy_.element(receiver).polygon == hierarchy_.element(emitter).polygon) return {};
  std::array<glm::vec3, 4> cr, ce;
  const int nr = hierarchy_.Corners(receiver, cr), ne = hierarchy_.Corners(emitter, ce);
  return transport::FormFactor(Span(cr, nr), Span(ce, ne), options_.form_factor);
}

double TransferEvaluator::PointKernel(const glm::dvec3& x, const glm::dvec3& n, NodeId emitter) const {
  if (!emitter.is_cluster()) {
    std::array<glm::vec3, 4> ce;
    const int ne = hierarchy_.Corners(emitter.index(), ce);
    return transport::PointToPolygonFormFactor(x, n, Span(ce, ne));
  }
  const glm::dvec3 d = glm::dvec3(hierarchy_.Center(emitter)) - x;
  const double dist2 = glm::dot(d, d);
  if (!(dist2 > 0.0)) return 0.0;
  const double cos_r = std::max(0.0, glm::dot(n, d) / std::sqrt(dist2));
  const double projected = static_cast<double>(hierarchy_.ProjectedArea(emitter.index(), glm::vec3(-d / std::sqrt(dist2))));
  return cos_r * projected / (M_PI * dist2 + projected);
}

void TransferEvaluator::PointKernels(std::span<const glm::dvec3> xs, const glm::dvec3& n, NodeId emitter,
                                     std::span<double> out) const {
  if (!emitter.is_cluster()) {
    std::array<glm::vec3, 4> ce;
    const int ne = hierarchy_.Corners(emitter.index(), ce);
    transport::PointToPolygonFormFactors(xs, n, Span(ce, ne), out);
    return;
  }
  for (size_t i = 0; i < xs.size(); ++i) out[i] = PointKernel(xs[i], n, emitter);
}

double TransferEvaluator::DistanceTo(const glm::dvec3& x, NodeId emitter) const {
  if (!emitter.is_cluster()) {
    std::array<glm::vec3, 4> ce;
    const int ne = hierarchy_.Corners(emitter.index(), ce);
    return transport::DistanceToPolygon(x, Span(ce, ne));
  }
  const double d = glm::length(glm::dvec3(hierarchy_.Center(emitter)) - x);
  return std::max(0.0, d - static_cast<double>(hierarchy_.Radius(emitter)));
}

TransferEvaluator::Leaf TransferEvaluator::PrepareLeaf(uint32_t element) const {
  Leaf leaf;
  leaf.element = element;
  leaf.corner_count = hierarchy_.Corners(element, leaf.corners);
  return leaf;
}

float TransferEvaluator::LeafUnoccluded(const Leaf& leaf, NodeId emitter) const {
  const NodeId receiver = NodeId::Element(leaf.element);
  if (emitter.is_cluster()) return Unoccluded(receiver, emitter);
  if (hierarchy_.element(leaf.element).polygon == hierarchy_.element(emitter.index()).polygon) return 0.f;
  std::array<glm::vec3, 4> ce;
  const int ne = hierarchy_.Corners(emitter.index(), ce);
  const double ff =
      transport::FormFactor(Span(leaf.corners, leaf.corner_count), Span(ce, ne), options_.form_factor).value;
  return ff > 0.0 ? static_cast<float>(ff) : 0.f;
}

Transfer TransferEvaluator::Evaluate(NodeId receiver, NodeId emitter, bool shaft_clear) const {
  return EvaluateImpl(receiver, emitter, shaft_clear, false);
}

Transfer TransferEvaluator::EvaluateDeferringVisibility(NodeId receiver, NodeId emitter) const {
  return EvaluateImpl(receiver, emitter, false, true);
}

Transfer TransferEvaluator::EvaluateImpl(NodeId receiver, NodeId emitter, bool shaft_clear, bool defer) const {
  // The spread needs the visibility: never deferred with it.
  defer = defer && !options_.compute_variation && options_.visibility_samples > 0 && visibility_ != nullptr;
  Transfer t;
  const float area_r = hierarchy_.NodeArea(receiver);

  // Surface to surface: the accurate kernel (Unoccluded).
  if (!receiver.is_cluster() && !emitter.is_cluster()) {
    const transport::FormFactorResult f = SurfaceFormFactor(receiver.index(), emitter.index());
    t.kernel_evaluations = static_cast<uint32_t>(f.evaluations);
    const float ff = f.value > 0.0 ? static_cast<float>(f.value) : 0.f;
    if (!(ff > 0.f)) return t;
    t.visibility = shaft_clear ? 1.f : defer ? kDeferredVisibility : Visibility(receiver, emitter, &t.rays);
    t.unoccluded = ff;
    t.coefficient = defer ? ff : t.unoccluded * t.visibility;
    t.coupling_area = area_r * ff;
    if (options_.compute_variation) {
      std::array<glm::vec3, 4> cr, ce;
      const int nr = hierarchy_.Corners(receiver.index(), cr), ne = hierarchy_.Corners(emitter.index(), ce);
      t.variation =
          static_cast<float>(PointSpread(Span(cr, nr), Span(ce, ne), static_cast<double>(ff))) * t.visibility;
    }
    return t;
  }

  // A cluster on either end.
  const float k = ClusterKernel(receiver, emitter, &t.must_refine);
  if (!(k > 0.f) && !t.must_refine) return t;
  const bool deferred = defer && k > 0.f;
  SeenSamples seen;
  t.visibility = !(k > 0.f) ? 1.f : deferred ? kDeferredVisibility : Visibility(receiver, emitter, &t.rays, &seen);
  t.receiver_seen = seen.receiver, t.emitter_seen = seen.emitter;
  t.unoccluded = k;
  t.coefficient = deferred ? k : k * t.visibility;
  t.coupling_area = EffectiveArea(hierarchy_, receiver, emitter) * k;
  // No cheap bound of the spread over a cluster's contents: the whole value.
  t.variation = t.coefficient;
  return t;
}

}  // namespace hrad
