#include "solver/near_field.h"

#include <algorithm>

#include <glm/geometric.hpp>

#include "geometry/polygon.h"
#include "solver/element_fit.h"
#include "util/max_channel.h"

namespace hrad {

namespace {

// A point on a contact line (a vertex where a wall meets the floor) lies in
// the emitter's plane, where the point kernel is 0 but its limit from the
// receiver's side is not: the point is moved this share of the way towards
// its leaf's centre first.
constexpr double kInsideShare = 1e-4;

// The fit's value at parameters (pu, pv) of the polygon.
glm::vec3 EvaluateFit(const std::array<glm::vec3, 4>& values, bool quad, const element_fit::Frame& f, double pu,
                      double pv) {
  const std::array<double, 4> w = element_fit::Weights(quad, (pu - f.u) / f.step, (pv - f.v) / f.step);
  glm::vec3 sum(0.f);
  for (size_t k = 0; k < element_fit::PointCount(quad); ++k) sum += static_cast<float>(w[k]) * values[k];
  return sum;
}

// The entries of `leaf` in a list of exact links sorted by leaf.
std::span<const NearField::Exact> ExactRange(const std::vector<NearField::Exact>& all, uint32_t leaf) {
  auto lo = std::lower_bound(all.begin(), all.end(), leaf,
                             [](const NearField::Exact& x, uint32_t v) { return x.leaf < v; });
  auto hi = std::upper_bound(lo, all.end(), leaf, [](uint32_t v, const NearField::Exact& x) { return v < x.leaf; });
  return {lo, hi};
}

}  // namespace

NearField::NearField(const Hierarchy& hierarchy, std::span<const Link> links, const RadiosityState& state,
                     glm::vec3 delivery_scale, bool leaf_corrected, ThreadPool& pool)
    : hierarchy_(hierarchy),
      links_(links),
      state_(state),
      delivery_scale_(delivery_scale),
      leaf_corrected_(leaf_corrected),
      transfer_(hierarchy, nullptr, TransferOptions{}) {
  const size_t ne = hierarchy.element_count(), polygons = hierarchy.scene().polygon_count();
  exposed_.Update(hierarchy, state.element_radiosity, pool);
  IndexNearLinks(SumClusters(), pool);
  // The fits, polygon by polygon (each writes only its own elements).
  fit_index_.assign(ne, kNoFit);
  fits_.assign(polygons, {});
  given_.assign(ne, glm::vec3(0.f));
  cluster_given_.assign(polygons, glm::vec3(0.f));
  shift_.assign(ne, glm::vec3(0.f));
  exact_.assign(polygons, {});
  pool.ParallelFor(polygons, std::max<size_t>(1, polygons / 256), [&](size_t begin, size_t end) {
    for (size_t p = begin; p < end; ++p) BuildPolygon(static_cast<uint32_t>(p));
  });
  given_ = {};
  cluster_given_ = {};
}

std::vector<float> NearField::SumClusters() {
  const Scene& scene = hierarchy_.scene();
  const size_t nc = hierarchy_.cluster_count();
  // Children before parents (pre-order: a child's index is larger).
  cluster_emission_.assign(nc, glm::vec3(0.f));
  std::vector<float> polygon_radius(nc, 0.f);
  for (size_t c = nc; c-- > 0;) {
    const ClusterNode& node = hierarchy_.cluster(static_cast<uint32_t>(c));
    glm::vec3 emitted(0.f);
    for (NodeId child : hierarchy_.children(node)) {
      if (child.is_cluster()) {
        emitted += hierarchy_.cluster(child.index()).area * cluster_emission_[child.index()];
        polygon_radius[c] = std::max(polygon_radius[c], polygon_radius[child.index()]);
      } else {
        emitted += hierarchy_.Area(child.index()) * scene.MaterialOf(hierarchy_.polygon_of(child.index())).emission;
        polygon_radius[c] = std::max(polygon_radius[c], hierarchy_.Radius(child));
      }
    }
    cluster_emission_[c] = node.area > 0.f ? emitted / node.area : glm::vec3(0.f);
  }
  return polygon_radius;
}

void NearField::IndexNearLinks(const std::vector<float>& polygon_radius, ThreadPool& pool) {
  const size_t ne = hierarchy_.element_count(), nc = hierarchy_.cluster_count();
  // Which ends of each link are near (bit 0: a, bit 1: b), in parallel.
  std::vector<uint8_t> near_end(links_.size(), 0);
  pool.ParallelFor(links_.size(), 4096, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const Link& l = links_[i];
      if (!(l.visibility > 0.f)) continue;
      for (uint32_t to_b = 0; to_b < 2; ++to_b) {
        const NodeId receiver = to_b ? l.b : l.a, emitter = to_b ? l.a : l.b;
        const float k = to_b ? ReverseCoefficient(hierarchy_, l.unoccluded, l.a, l.b) : l.unoccluded;
        if (k * l.visibility * Ratio(l, emitter) * MaxChannel(Radiosity(emitter)) < kLeastShare * MaxChannel(Radiosity(receiver)))
          continue;
        const float scale = receiver.is_cluster() ? polygon_radius[receiver.index()] : hierarchy_.Radius(receiver);
        if (Gap(receiver, emitter) < static_cast<double>(kNearGap * scale))
          near_end[i] |= static_cast<uint8_t>(1u << to_b);
      }
    }
  });
  GatherFar(near_end);
  // Counted per receiver, then placed (CSR).
  element_first_.assign(ne + 1, 0);
  cluster_first_.assign(nc + 1, 0);
  auto receiver_of = [&](uint32_t i, uint32_t to_b) { return to_b ? links_[i].b : links_[i].a; };
  for (uint32_t i = 0; i < links_.size(); ++i)
    for (uint32_t to_b = 0; to_b < 2; ++to_b) {
      if (!(near_end[i] & (1u << to_b))) continue;
      const NodeId r = receiver_of(i, to_b);
      ++(r.is_cluster() ? cluster_first_[r.index() + 1] : element_first_[r.index() + 1]);
      ++near_links_;
    }
  for (size_t e = 0; e < ne; ++e) element_first_[e + 1] += element_first_[e];
  for (size_t c = 0; c < nc; ++c) cluster_first_[c + 1] += cluster_first_[c];
  element_arrivals_.resize(element_first_[ne]);
  cluster_arrivals_.resize(cluster_first_[nc]);
  std::vector<uint32_t> fill_e(element_first_.begin(), element_first_.end() - 1);
  std::vector<uint32_t> fill_c(cluster_first_.begin(), cluster_first_.end() - 1);
  for (uint32_t i = 0; i < links_.size(); ++i)
    for (uint32_t to_b = 0; to_b < 2; ++to_b) {
      if (!(near_end[i] & (1u << to_b))) continue;
      const NodeId r = receiver_of(i, to_b);
      const uint32_t code = i << 1 | to_b;
      if (r.is_cluster()) {
        cluster_arrivals_[fill_c[r.index()]++] = code;
      } else {
        element_arrivals_[fill_e[r.index()]++] = code;
      }
    }
}

void NearField::GatherFar(const std::vector<uint8_t>& near_end) {
  const size_t ne = hierarchy_.element_count(), nc = hierarchy_.cluster_count();
  far_element_.assign(ne, 0.f);
  far_from_clusters_.assign(hierarchy_.scene().polygon_count(), 0.f);
  // The clusters' far links as their directional irradiance (CSR), to be
  // pushed to their polygons with each polygon's cosine, as the solve does.
  std::vector<uint32_t> first(nc + 1, 0);
  auto far_end = [&](size_t i, uint32_t to_b) {
    return links_[i].visibility > 0.f && !(near_end[i] & (1u << to_b));
  };
  for (size_t i = 0; i < links_.size(); ++i)
    for (uint32_t to_b = 0; to_b < 2; ++to_b) {
      const NodeId r = to_b ? links_[i].b : links_[i].a;
      if (r.is_cluster() && far_end(i, to_b)) ++first[r.index() + 1];
    }
  for (size_t c = 0; c < nc; ++c) first[c + 1] += first[c];
  std::vector<DirectionalIrradiance> arrivals(first[nc]);
  std::vector<uint32_t> fill(first.begin(), first.end() - 1);
  for (size_t i = 0; i < links_.size(); ++i) {
    const Link& l = links_[i];
    for (uint32_t to_b = 0; to_b < 2; ++to_b) {
      if (!far_end(i, to_b)) continue;
      const NodeId receiver = to_b ? l.b : l.a, emitter = to_b ? l.a : l.b;
      const float k = to_b ? ReverseCoefficient(hierarchy_, l.unoccluded, l.a, l.b) : l.unoccluded;
      const glm::vec3 h = k * l.visibility * Ratio(l, emitter) * Reflected(emitter);
      if (!receiver.is_cluster()) {
        far_element_[receiver.index()] += h.x + h.y + h.z;
        continue;
      }
      glm::vec3 d = hierarchy_.Center(emitter) - hierarchy_.Center(receiver);
      const float len = glm::length(d);
      arrivals[fill[receiver.index()]++] = {len > 0.f ? d / len : glm::vec3(0.f), h};
    }
  }
  // Down the cluster tree (pre-order: a cluster's subtree follows it).
  std::vector<DirectionalIrradiance> dirs;
  struct Visit {
    NodeId node;
    size_t mark;  // dirs' size when it was reached
  };
  std::vector<Visit> todo{{hierarchy_.root(), 0}};
  while (!todo.empty()) {
    const Visit v = todo.back();
    todo.pop_back();
    dirs.resize(v.mark);
    if (!v.node.is_cluster()) {
      const glm::vec3 n = hierarchy_.Normal(v.node.index());
      const glm::vec3 h = IrradianceOn(n, dirs);
      far_from_clusters_[hierarchy_.polygon_of(v.node.index())] = h.x + h.y + h.z;
      continue;
    }
    const uint32_t c = v.node.index();
    for (uint32_t i = first[c]; i < first[c + 1]; ++i) dirs.push_back(arrivals[i]);
    for (NodeId child : hierarchy_.children(hierarchy_.cluster(c))) todo.push_back({child, dirs.size()});
  }
}

size_t NearField::bytes() const {
  size_t bytes = (element_first_.capacity() + element_arrivals_.capacity() + cluster_first_.capacity() +
                  cluster_arrivals_.capacity() + fit_index_.capacity()) *
                     sizeof(uint32_t) +
                 (cluster_emission_.capacity() + shift_.capacity()) * sizeof(glm::vec3) +
                 (far_element_.capacity() + far_from_clusters_.capacity()) * sizeof(float) +
                 exact_.capacity() * sizeof(exact_[0]) + fits_.capacity() * sizeof(fits_[0]) + exposed_.bytes();
  for (const auto& e : exact_) bytes += e.capacity() * sizeof(Exact);
  for (const auto& f : fits_) bytes += f.capacity() * sizeof(f[0]);
  return bytes;
}

double NearField::Gap(NodeId receiver, NodeId emitter) const {
  const double d = transfer_.DistanceTo(glm::dvec3(hierarchy_.Center(receiver)), emitter);
  return std::max(0.0, d - static_cast<double>(hierarchy_.Radius(receiver)));
}

float NearField::Ratio(const Link& l, NodeId emitter) const {
  return emitter.is_cluster() ? exposed_.Ratio(emitter.index(), l.seen(emitter == l.b)) : 1.f;
}

glm::vec3 NearField::Radiosity(NodeId emitter) const {
  return emitter.is_cluster() ? state_.cluster_radiosity[emitter.index()] : state_.element_radiosity[emitter.index()];
}

glm::vec3 NearField::Reflected(NodeId emitter) const {
  const Scene& scene = hierarchy_.scene();
  const glm::vec3 e = emitter.is_cluster() ? cluster_emission_[emitter.index()]
                                           : scene.MaterialOf(hierarchy_.polygon_of(emitter.index())).emission;
  return glm::max(Radiosity(emitter) - e, glm::vec3(0.f));
}

void NearField::BuildPolygon(uint32_t polygon) {
  std::vector<Exact>& exact = exact_[polygon];
  PolygonBuild b{polygon, hierarchy_.scene().IsQuad(polygon), glm::dvec3(hierarchy_.Normal(polygon)), exact,
                 {}, {}, {}};
  // A level per subdivision depth (at most 30, SolverOptions) and the root's.
  b.levels.resize(32);
  b.down.resize(32);
  const NodeId self = NodeId::Element(polygon);
  // The clusters' near links: down from the root to the polygon's leaf
  // cluster (pre-order: a cluster's subtree is the indices from it to its
  // next sibling's), each pushed to the polygon with its cosine.
  const double limit = static_cast<double>(kNearGap * hierarchy_.Radius(self));
  const uint32_t target = hierarchy_.ClusterOf(self);
  uint32_t c = 0;
  for (;;) {
    for (uint32_t i = cluster_first_[c]; i < cluster_first_[c + 1]; ++i) {
      const uint32_t code = cluster_arrivals_[i];
      const Link& l = links_[code >> 1];
      const bool to_b = (code & 1u) != 0;
      const NodeId receiver = to_b ? l.b : l.a, emitter = to_b ? l.a : l.b;
      if (!(Gap(self, emitter) < limit)) continue;
      const glm::vec3 d = hierarchy_.Center(emitter) - hierarchy_.Center(receiver);
      const float len = glm::length(d);
      const float cosine = len > 0.f ? std::max(0.f, glm::dot(glm::vec3(b.normal), d / len)) : 0.f;
      const float given = to_b ? ReverseCoefficient(hierarchy_, l.unoccluded, l.a, l.b) : l.unoccluded;
      cluster_given_[polygon] += cosine * given * l.visibility * Ratio(l, emitter) * Radiosity(emitter);
      b.levels[0].push_back({code, true});
    }
    if (c == target) break;
    uint32_t next = c;
    for (NodeId child : hierarchy_.children(hierarchy_.cluster(c)))
      if (child.is_cluster() && child.index() <= target) next = child.index();
    if (next == c) break;  // not below c: a hierarchy this does not know
    c = next;
  }
  Place(polygon, 0, b);
  std::sort(exact.begin(), exact.end(), [](const Exact& x, const Exact& y) { return x.leaf < y.leaf; });
  exact.shrink_to_fit();
  // Each leaf's shift, down the subtree with what its ancestors gave it.
  struct Visit {
    uint32_t element;
    uint32_t depth;
    glm::vec3 given;  // by the ancestors' near links and the clusters'
  };
  std::vector<uint32_t> path;
  std::vector<Visit> todo{{polygon, 0, cluster_given_[polygon]}};
  while (!todo.empty()) {
    const Visit v = todo.back();
    todo.pop_back();
    path.resize(v.depth);
    path.push_back(v.element);
    const ElementNode el = hierarchy_.element(v.element);
    if (el.first_child == kNoChild) {
      shift_[v.element] = ShiftOf(b, path, v.given);
      continue;
    }
    for (uint32_t k = 0; k < 4; ++k) todo.push_back({el.first_child + k, v.depth + 1, v.given + given_[v.element]});
  }
  // What the points read: the fits' reflected parts.
  std::vector<std::array<glm::vec3, 4>>& kept = fits_[polygon];
  kept.reserve(b.fits.size());
  for (const Fit& f : b.fits) kept.push_back(f.reflected);
}

glm::vec3 NearField::ShiftOf(const PolygonBuild& b, std::span<const uint32_t> path, glm::vec3 given) const {
  const uint32_t leaf = path.back();
  // The leaf's mean of a bilinear fit is its value at the leaf's centre
  // (of its parameter square or triangle).
  const element_fit::Frame lf = element_fit::FrameOf(hierarchy_.element(leaf));
  const double c = b.quad ? 0.5 : 1.0 / 3.0;
  const double pu = lf.ParamU(c), pv = lf.ParamV(c);
  glm::vec3 sum = -given;
  for (uint32_t e : path)
    if (fit_index_[e] != kNoFit)
      sum += EvaluateFit(b.fits[fit_index_[e]].full, b.quad, element_fit::FrameOf(hierarchy_.element(e)), pu, pv);
  // The inherited links not smooth down to the leaf: the point kernel's
  // mean at its Gauss points, even where the emitter touches the leaf (the
  // kernel singular at its edge): the area form factor there changed the
  // Cornell box's RMS from 0.0908 to 0.0912, at 450,000 form factors in
  // SH's output.
  std::array<glm::dvec3, 4> xs;
  size_t points = 0;
  for (const Exact& x : ExactRange(b.exact, leaf)) {
    if (!x.inherited) continue;
    if (points == 0) points = FitPoints(leaf, b.polygon, b.quad, xs);
    const Link& l = links_[x.code >> 1];
    const NodeId emitter = (x.code & 1u) ? l.a : l.b;
    std::array<Sent, 4> at;
    EmitterAtPoints({xs.data(), points}, b.normal, emitter, {at.data(), points});
    glm::vec3 mean(0.f);
    for (size_t k = 0; k < points; ++k) mean += at[k].full;
    mean /= static_cast<float>(points);
    sum += l.visibility * Ratio(l, emitter) * mean;
  }
  return sum;
}

void NearField::Place(uint32_t e, size_t depth, PolygonBuild& b) {
  const ElementNode el = hierarchy_.element(e);
  const bool leaf = el.first_child == kNoChild;
  std::vector<Pending>& here = b.levels[depth];
  std::vector<Pending>& down = b.down[depth];
  down.clear();
  // The element's own links: a leaf's are placed here; an inner element
  // gave its children its mean of them, and they pass down.
  for (uint32_t i = element_first_[e]; i < element_first_[e + 1]; ++i) {
    const uint32_t code = element_arrivals_[i];
    if (leaf) {
      here.push_back({code, false});
      continue;
    }
    if (leaf_corrected_) {  // the solve gave the leaves their own kernels: their variation alone
      down.push_back({code, false});
      continue;
    }
    const Link& l = links_[code >> 1];
    const bool to_b = (code & 1u) != 0;
    const float given = to_b ? ReverseCoefficient(hierarchy_, l.unoccluded, l.a, l.b) : l.unoccluded;
    given_[e] += given * l.visibility * Ratio(l, to_b ? l.a : l.b) * Radiosity(to_b ? l.a : l.b);
    down.push_back({code, true});
  }
  if (!here.empty()) {
    // The element's geometry and fit points, once for all its links.
    std::array<glm::vec3, 4> corners;
    const int n = hierarchy_.Corners(e, corners);
    const std::span<const glm::vec3> c(corners.data(), static_cast<size_t>(n));
    const glm::dvec3 centroid(geometry::Centroid(c));
    const double reach = kSmoothDiameters * transport::Diameter(c);
    std::array<glm::dvec3, 4> xs;
    size_t points = 0;
    Fit* fit = nullptr;  // made with the first link smooth here
    for (const Pending& p : here) {
      const Link& l = links_[p.code >> 1];
      const NodeId emitter = (p.code & 1u) ? l.a : l.b;
      if (!(transfer_.DistanceTo(centroid, emitter) > reach)) {
        if (leaf) {
          b.exact.push_back({e, p.code, p.inherited});
        } else {
          down.push_back(p);
        }
        continue;
      }
      // Smooth here: into the fit.
      if (!fit) {
        fit_index_[e] = static_cast<uint32_t>(b.fits.size());
        fit = &b.fits.emplace_back();
        points = FitPoints(e, b.polygon, b.quad, xs);
      }
      const float sent = l.visibility * Ratio(l, emitter);
      std::array<Sent, 4> at;
      EmitterAtPoints({xs.data(), points}, b.normal, emitter, {at.data(), points});
      for (size_t k = 0; k < points; ++k) {
        // A leaf's own links change only its variation (LeafShift: inherited links alone).
        if (p.inherited) fit->full[k] += sent * at[k].full;
        fit->reflected[k] += sent * at[k].reflected;
      }
    }
  }
  if (leaf || depth + 1 >= b.levels.size()) return;
  for (uint32_t k = 0; k < 4; ++k) {
    b.levels[depth + 1] = b.down[depth];  // each child its own copy: a leaf adds its own links to it
    Place(el.first_child + k, depth + 1, b);
  }
}

std::span<const NearField::Exact> NearField::ExactOf(uint32_t polygon, uint32_t leaf) const {
  return ExactRange(exact_[polygon], leaf);
}

size_t NearField::FitPoints(uint32_t element, uint32_t polygon, bool quad, std::array<glm::dvec3, 4>& xs) const {
  const element_fit::Frame f = element_fit::FrameOf(hierarchy_.element(element));
  const size_t points = element_fit::PointCount(quad);
  for (size_t k = 0; k < points; ++k) {
    const auto& g = element_fit::Point(quad, k);
    xs[k] = glm::dvec3(
        hierarchy_.PointOnPolygon(polygon, static_cast<float>(f.ParamU(g[0])), static_cast<float>(f.ParamV(g[1]))));
  }
  return points;
}

void NearField::Prepare(uint32_t polygon, Polygon& out) const {
  out.polygon = polygon;
  out.normal = glm::dvec3(hierarchy_.Normal(polygon));
}

size_t NearField::PathTo(uint32_t polygon, glm::vec3 point, std::array<uint32_t, 64>& path, glm::vec2& uv) const {
  const bool quad = hierarchy_.scene().IsQuad(polygon);
  uv = hierarchy_.ParamAt(polygon, point);
  size_t depth = 0;
  uint32_t e = polygon;
  for (;;) {
    path[depth++] = e;
    const ElementNode el = hierarchy_.element(e);
    if (el.first_child == kNoChild || depth == path.size()) return depth;
    e = el.first_child + Hierarchy::ChildAt(el, quad, uv.x, uv.y);
  }
}

glm::vec3 NearField::At(const Polygon& p, glm::vec3 point) const {
  const bool quad = hierarchy_.scene().IsQuad(p.polygon);
  std::array<uint32_t, 64> path;
  glm::vec2 uv;
  const size_t depth = PathTo(p.polygon, point, path, uv);
  const uint32_t leaf = path[depth - 1];
  glm::vec3 sum(0.f);
  for (size_t d = 0; d < depth; ++d)
    if (const std::array<glm::vec3, 4>* fit = FitOf(p.polygon, path[d]))
      sum += EvaluateFit(*fit, quad, element_fit::FrameOf(hierarchy_.element(path[d])),
                         static_cast<double>(uv.x), static_cast<double>(uv.y));
  const std::span<const Exact> exact = ExactOf(p.polygon, leaf);
  if (!exact.empty()) {
    const glm::dvec3 x0(point);
    const glm::dvec3 x = x0 + kInsideShare * (glm::dvec3(hierarchy_.Center(NodeId::Element(leaf))) - x0);
    for (const Exact& e : exact) {
      const Link& l = links_[e.code >> 1];
      const NodeId emitter = (e.code & 1u) ? l.a : l.b;
      sum += l.visibility * Ratio(l, emitter) * EmitterAt(x, p.normal, emitter).reflected;
    }
  }
  return delivery_scale_ * sum;
}

void NearField::EmitterAtPoints(std::span<const glm::dvec3> xs, const glm::dvec3& normal, NodeId emitter,
                                std::span<Sent> out) const {
  // Where no point is near enough to part the emitter, its kernels in one
  // call (the emitter's edges prepared once).
  const bool whole = emitter.is_cluster() || hierarchy_.element(emitter.index()).first_child == kNoChild ||
                     std::none_of(xs.begin(), xs.end(), [&](const glm::dvec3& x) { return Parts(x, emitter); });
  if (!whole) {
    for (size_t k = 0; k < xs.size(); ++k) out[k] = EmitterAt(xs[k], normal, emitter);
    return;
  }
  std::array<double, 4> kernel{};
  transfer_.PointKernels(xs, normal, emitter, {kernel.data(), xs.size()});
  const glm::vec3 b = Radiosity(emitter), r = Reflected(emitter);
  for (size_t k = 0; k < xs.size(); ++k) {
    const float kk = static_cast<float>(std::max(0.0, kernel[k]));
    out[k] = {kk * b, kk * r};
  }
}

bool NearField::Parts(const glm::dvec3& x, NodeId element) const {
  return !(transfer_.DistanceTo(x, element) > kEmitterSmoothDiameters * 2.0 * static_cast<double>(hierarchy_.Radius(element)));
}

NearField::Sent NearField::EmitterAt(const glm::dvec3& x, const glm::dvec3& normal, NodeId emitter) const {
  if (emitter.is_cluster()) {
    const float k = static_cast<float>(std::max(0.0, transfer_.PointKernel(x, normal, emitter)));
    return {k * Radiosity(emitter), k * Reflected(emitter)};
  }
  // The point kernel of an element is the sum of its children's: where
  // the point is near, each part sends what it reflects itself.
  std::array<uint32_t, kDescentStack> stack;
  size_t top = 0;
  stack[top++] = emitter.index();
  Sent sum{glm::vec3(0.f), glm::vec3(0.f)};
  while (top > 0) {
    const uint32_t d = stack[--top];
    const NodeId node = NodeId::Element(d);
    const ElementNode el = hierarchy_.element(d);
    if (el.first_child != kNoChild && top + 4 <= stack.size() && Parts(x, node)) {
      for (uint32_t k = 0; k < 4; ++k) stack[top++] = el.first_child + k;
      continue;
    }
    const double k = transfer_.PointKernel(x, normal, node);
    if (k > 0.0) {
      sum.full += static_cast<float>(k) * Radiosity(node);
      sum.reflected += static_cast<float>(k) * Reflected(node);
    }
  }
  return sum;
}

glm::vec3 NearField::LeafShift(const Polygon& p, glm::vec3 centre) const {
  std::array<uint32_t, 64> path;
  glm::vec2 uv;
  const size_t depth = PathTo(p.polygon, centre, path, uv);
  return delivery_scale_ * shift_[path[depth - 1]];
}

}  // namespace hrad
