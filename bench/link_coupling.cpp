// The light each link carries against what it should carry, by kind of link:
// the standard solver at the defaults (or a given epsilon), then for every
// link (a, b) and each direction the power it moves per unit radiosity of
// its emitting end, as the solver moves it, against a Monte Carlo estimate
// of the exact coupling of the two ends' contents, the integral of
// G V = cos cos V / (pi r^2) over both (one-sided cosines, visibility by
// rays), for the emitter's radiosity spread evenly over it as the link
// assumes. Weighted by the emitter's radiosity after the solve (green), the
// sums say which kinds of link lose the light a closed scene loses (issue
// 15: the halls absorb less than their lamps emit). Not Google Benchmark.
//
// The solver's power to `a` through a link: surface a, A_a K V; cluster a,
// sum of A_i max(0, n_i . w) over its polygons (the push-pull's cosine, w
// from a's centre to b's) times K V, estimated from the same draws. To b:
// the same with the coefficient K A'_a / A'_b (ReverseCoefficient).
// Columns: solver/exact (the link as solved), open (both without
// visibility), directional (the emitter's actual projected area, from the
// draws, in place of the solver's), centre/open and centre J/open (the
// centres' kernel with both ends' actual projected areas, without and with
// the pairs' mean d^2 / r^2, against the open integral). Surface pairs are
// split by their visibility estimate, links with a cluster by the
// separation of their centres over the sum of their radii. Last, per
// receiving polygon (first 64), the solver's transfers into its surface
// ends against the exact coupling of the leaves' radiosity: whether a
// polygon that the lit scene shows too dark is fed too little by its links
// or by emitters that are themselves too dark.
//   link_coupling SCENE [epsilon] [pairs per link]
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <glm/geometric.hpp>

#include "bench/diagnostic_scene.h"
#include "hrad/scene_io.h"
#include "hrad/solver.h"
#include "solver/hrc_solver.h"
#include "transport/transfer.h"
#include "util/parallel.h"
#include "util/random.h"
#include "visibility/visibility.h"

namespace {

using namespace hrad;

struct PointOn {
  glm::vec3 point;
  glm::vec3 normal;
  uint32_t polygon;
};

// A point drawn uniformly by area over a node's contents.
PointOn Draw(const Hierarchy& h, NodeId node, Rng& rng) {
  while (node.is_cluster()) {
    const ClusterNode& c = h.cluster(node.index());
    double target = rng.UniformDouble() * static_cast<double>(c.area);
    NodeId pick = h.children(c).back();
    for (NodeId child : h.children(c)) {
      target -= static_cast<double>(h.NodeArea(child));
      if (target < 0.0) {
        pick = child;
        break;
      }
    }
    node = pick;
  }
  std::array<glm::vec3, 4> c;
  const int n = h.Corners(node.index(), c);
  auto triangle_area = [](glm::vec3 a, glm::vec3 b, glm::vec3 d) { return 0.5f * glm::length(glm::cross(b - a, d - a)); };
  glm::vec3 a = c[0], b = c[1], d = c[2];
  if (n == 4) {
    const float first = triangle_area(c[0], c[1], c[2]), second = triangle_area(c[0], c[2], c[3]);
    if (rng.Uniform() * (first + second) >= first) b = c[2], d = c[3];
  }
  float u = rng.Uniform(), v = rng.Uniform();
  if (u + v > 1.f) u = 1.f - u, v = 1.f - v;
  return {a + u * (b - a) + v * (d - a), h.Normal(node.index()), h.element(node.index()).polygon};
}

const char* KindName(int k) {
  static const char* names[] = {"surface <- surface", "surface <- cluster", "cluster <- surface", "cluster <- cluster"};
  return names[k];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: link_coupling SCENE [epsilon] [pairs per link]\n");
    return 2;
  }
  auto loaded = LoadDiagnosticScene(argv[1]);
  if (!loaded) return 1;
  SolverOptions options;
  if (argc > 2 && std::atof(argv[2]) > 0) options.epsilon = std::strtod(argv[2], nullptr);
  const int pairs = argc > 3 ? std::clamp(std::atoi(argv[3]), 1, 4096) : 64;
  HrcSolver solver(loaded->scene, *loaded->visibility, options);
  SolveStats stats;
  if (!solver.Run(stats, {}).ok()) return 1;
  const Hierarchy& h = solver.hierarchy();
  const RadiosityState& state = solver.state();
  const std::vector<Link>& links = solver.links();
  const float lift = loaded->visibility->offset();
  auto radiosity = [&](NodeId n) {
    return n.is_cluster() ? state.cluster_radiosity[n.index()].y : state.element_radiosity[n.index()].y;
  };

  // Per kind (receiver kind * 2 + emitter kind), per separation bin of
  // cluster links: sum of B_e x model and B_e x exact.
  constexpr int kBins = 5;
  const float edges[kBins] = {1.5f, 2.f, 3.f, 5.f, 1e30f};
  struct Sums {
    double model[4][kBins] = {}, exact[4][kBins] = {}, exact_b[4][kBins] = {}, model_open[4][kBins] = {}, exact_open[4][kBins] = {}, model_dir[4][kBins] = {}, centre[4][kBins] = {}, centre_j[4][kBins] = {};
    uint64_t count[4][kBins] = {};
  };
  std::vector<Sums> partial(links.size() / 256 + 1);
  // Per link and direction into a surface: what the solver moved and the
  // exact coupling of the leaves' radiosity (summed per receiving polygon below).
  struct Into {
    double model = 0.0, exact_b = 0.0;
  };
  std::vector<std::array<Into, 2>> into(links.size());
  ThreadPool::Default().ParallelFor(links.size(), 256, [&](size_t begin, size_t end) {
    Sums& s = partial[begin / 256];
    std::vector<Segment> segments(static_cast<size_t>(pairs));
    std::vector<uint8_t> visible(static_cast<size_t>(pairs));
    std::vector<double> g(static_cast<size_t>(pairs));
    std::vector<double> bx(static_cast<size_t>(pairs)), by(static_cast<size_t>(pairs));  // the leaves' B at the ends
    for (size_t i = begin; i < end; ++i) {
      const Link& l = links[i];
      Rng rng(0x51ED, i);
      const glm::vec3 w0 = h.Center(l.b) - h.Center(l.a);
      const float dist = glm::length(w0);
      const glm::vec3 w = dist > 0.f ? w0 / dist : glm::vec3(0.f, 0.f, 1.f);
      double facing_a = 0.0, facing_b = 0.0;  // means of max(0, n . w) at a and of max(0, -n . w) at b
      double inv_r2 = 0.0;                    // mean of d^2 / r^2 over the pairs
      for (int k = 0; k < pairs; ++k) {
        const PointOn x = Draw(h, l.a, rng), y = Draw(h, l.b, rng);
        facing_a += static_cast<double>(std::max(0.f, glm::dot(x.normal, w)));
        facing_b += static_cast<double>(std::max(0.f, -glm::dot(y.normal, w)));
        const glm::vec3 d = y.point - x.point;
        const float r2 = glm::dot(d, d);
        const float inv_r = r2 > 0.f ? 1.f / std::sqrt(r2) : 0.f;
        inv_r2 += r2 > 0.f ? static_cast<double>(dist * dist / r2) : 0.0;
        const float cx = std::max(0.f, glm::dot(x.normal, d) * inv_r), cy = std::max(0.f, -glm::dot(y.normal, d) * inv_r);
        g[static_cast<size_t>(k)] = r2 > 0.f ? static_cast<double>(cx * cy / (static_cast<float>(M_PI) * r2)) : 0.0;
        segments[static_cast<size_t>(k)] = {x.point + lift * x.normal, y.point + lift * y.normal};
        auto leaf_b = [&](const PointOn& p) {
          const glm::vec2 uv = h.ParamAt(p.polygon, p.point);
          return static_cast<double>(state.element_radiosity[h.LeafAt(p.polygon, uv.x, uv.y)].y);
        };
        bx[static_cast<size_t>(k)] = leaf_b(x), by[static_cast<size_t>(k)] = leaf_b(y);
      }
      loaded->visibility->TestSegmentsSerial(segments, visible);
      double gv = 0.0, g_open = 0.0, gv_bx = 0.0, gv_by = 0.0;
      for (int k = 0; k < pairs; ++k) {
        gv += g[static_cast<size_t>(k)] * static_cast<double>(visible[static_cast<size_t>(k)]);
        gv_bx += bx[static_cast<size_t>(k)] * g[static_cast<size_t>(k)] * static_cast<double>(visible[static_cast<size_t>(k)]);
        gv_by += by[static_cast<size_t>(k)] * g[static_cast<size_t>(k)] * static_cast<double>(visible[static_cast<size_t>(k)]);
        g_open += g[static_cast<size_t>(k)];
      }
      const double area_a = static_cast<double>(h.NodeArea(l.a)), area_b = static_cast<double>(h.NodeArea(l.b));
      const double exact = area_a * area_b * gv / pairs, exact_open = area_a * area_b * g_open / pairs;
      const double kv = static_cast<double>(l.unoccluded) * static_cast<double>(l.visibility);
      const double receive_a = l.a.is_cluster() ? area_a * facing_a / pairs : area_a;
      const double receive_b = l.b.is_cluster() ? area_b * facing_b / pairs : area_b;
      const double to_a = kv * receive_a;
      const double reverse = static_cast<double>(ReverseCoefficient(h, 1.f, l.a, l.b));
      const double to_b = kv * reverse * receive_b;
      // Surface pairs by their visibility: all rays blocked, some, none.
      const double open_k = static_cast<double>(l.unoccluded);
      const double to_a_open = open_k * receive_a;
      const double to_b_open = open_k * reverse * receive_b;
      int bin = l.visibility <= 0.f ? 0 : (l.visibility < 1.f ? 1 : 2);
      if (l.a.is_cluster() || l.b.is_cluster()) {
        bin = 0;
        const float ratio = dist / (h.Radius(l.a) + h.Radius(l.b));
        while (bin < kBins - 1 && ratio >= edges[bin]) ++bin;
      }
      const int kind_a = (l.a.is_cluster() ? 2 : 0) + (l.b.is_cluster() ? 1 : 0);
      const int kind_b = (l.b.is_cluster() ? 2 : 0) + (l.a.is_cluster() ? 1 : 0);
      const double bb = static_cast<double>(radiosity(l.b)), ba = static_cast<double>(radiosity(l.a));
      // The same with a cluster emitter's actual projected area in place of
      // the solver's (EffectiveArea towards the other end).
      auto actual = [&](NodeId n, NodeId other, double facing) {
        const double model = static_cast<double>(EffectiveArea(h, n, other));
        return n.is_cluster() && model > 0.0 ? static_cast<double>(h.NodeArea(n)) * facing / pairs / model : 1.0;
      };
      const double to_a_dir = to_a * actual(l.b, l.a, facing_b), to_b_dir = to_b * actual(l.a, l.b, facing_a);
      s.model_dir[kind_a][bin] += bb * to_a_dir, s.model_dir[kind_b][bin] += ba * to_b_dir;
      // The centres' model with both ends' actual projected areas, without
      // and with the pairs' mean d^2 / r^2 (both without visibility).
      if (l.a.is_cluster() || l.b.is_cluster()) {
        const double pa = l.a.is_cluster() ? area_a * facing_a / pairs : area_a * std::max(0.0, static_cast<double>(glm::dot(h.Normal(l.a.index()), w)));
        const double pb = l.b.is_cluster() ? area_b * facing_b / pairs : area_b * std::max(0.0, -static_cast<double>(glm::dot(h.Normal(l.b.index()), w)));
        const double centre = pa * pb / (M_PI * static_cast<double>(dist) * static_cast<double>(dist));
        s.centre[kind_a][bin] += bb * centre, s.centre[kind_b][bin] += ba * centre;
        s.centre_j[kind_a][bin] += bb * centre * inv_r2 / pairs, s.centre_j[kind_b][bin] += ba * centre * inv_r2 / pairs;
      }
      into[i][0] = {bb * to_a, area_a * area_b * gv_by / pairs};
      into[i][1] = {ba * to_b, area_a * area_b * gv_bx / pairs};
      s.model[kind_a][bin] += bb * to_a, s.exact[kind_a][bin] += bb * exact, ++s.count[kind_a][bin];
      s.model[kind_b][bin] += ba * to_b, s.exact[kind_b][bin] += ba * exact, ++s.count[kind_b][bin];
      // The exact coupling of the leaves' own radiosity at the emitting end.
      s.exact_b[kind_a][bin] += area_a * area_b * gv_by / pairs, s.exact_b[kind_b][bin] += area_a * area_b * gv_bx / pairs;
      s.model_open[kind_a][bin] += bb * to_a_open, s.exact_open[kind_a][bin] += bb * exact_open;
      s.model_open[kind_b][bin] += ba * to_b_open, s.exact_open[kind_b][bin] += ba * exact_open;
    }
  });
  Sums total;
  for (const Sums& s : partial)
    for (int k = 0; k < 4; ++k)
      for (int b = 0; b < kBins; ++b)
        total.model[k][b] += s.model[k][b], total.exact[k][b] += s.exact[k][b], total.exact_b[k][b] += s.exact_b[k][b], total.count[k][b] += s.count[k][b],
        total.model_open[k][b] += s.model_open[k][b], total.exact_open[k][b] += s.exact_open[k][b], total.model_dir[k][b] += s.model_dir[k][b], total.centre[k][b] += s.centre[k][b], total.centre_j[k][b] += s.centre_j[k][b];
  double all_model = 0, all_exact = 0, all_exact_b = 0;
  for (int k = 0; k < 4; ++k)
    for (int b = 0; b < kBins; ++b) all_model += total.model[k][b], all_exact += total.exact[k][b], all_exact_b += total.exact_b[k][b];
  std::printf("%s: epsilon %g, %zu links, %d pairs a link; power carried (B_e-weighted, green)\n", argv[1],
              options.epsilon, links.size(), pairs);
  std::printf("all: solver %.6g, exact %.6g, solver/exact %.4f; exact of the leaves' radiosity %.6g, solver/that %.4f\n",
              all_model, all_exact, all_model / all_exact, all_exact_b, all_model / all_exact_b);
  const char* bin_names[kBins] = {"< 1.5", "1.5-2", "2-3", "3-5", ">= 5"};
  const char* visibility_names[3] = {"V 0", "V part", "V 1"};
  for (int k = 0; k < 4; ++k)
    for (int b = 0; b < kBins; ++b) {
      if (total.count[k][b] == 0) continue;
      // "open": both without visibility.
      std::printf("  %-20s %-6s %9llu directions: solver/exact %.4f, leaves' B %.4f (lost %+.4f), open %.4f, directional %.4f, centre/open %.4f, centre J/open %.4f, share of exact %.4f, lost %+.4f of all\n",
                  KindName(k), k == 0 ? visibility_names[b] : bin_names[b],
                  static_cast<unsigned long long>(total.count[k][b]), total.model[k][b] / total.exact[k][b],
                  total.model[k][b] / total.exact_b[k][b], (total.model[k][b] - total.exact_b[k][b]) / all_exact_b,
                  total.model_open[k][b] / total.exact_open[k][b], total.model_dir[k][b] / total.exact[k][b],
                  total.centre[k][b] / total.exact_open[k][b], total.centre_j[k][b] / total.exact_open[k][b],
                  total.exact[k][b] / all_exact,
                  (total.model[k][b] - total.exact[k][b]) / all_exact);
    }
  // Per receiving polygon (surface ends only): the solver's transfers
  // against the exact coupling of the leaves' radiosity.
  std::vector<Into> per_polygon(loaded->scene.polygon_count());
  for (size_t i = 0; i < links.size(); ++i) {
    const NodeId ends[2] = {links[i].a, links[i].b};
    for (int d = 0; d < 2; ++d) {
      if (ends[d].is_cluster()) continue;
      Into& p = per_polygon[h.element(ends[d].index()).polygon];
      p.model += into[i][static_cast<size_t>(d)].model, p.exact_b += into[i][static_cast<size_t>(d)].exact_b;
    }
  }
  std::printf("per receiving polygon (surface ends): solver, exact of the leaves' B, solver/exact\n");
  for (size_t p = 0; p < per_polygon.size() && p < 64; ++p) {
    if (!(per_polygon[p].exact_b > 0.0)) continue;
    const glm::vec3 n = h.Normal(static_cast<uint32_t>(p));
    std::printf("  polygon %3zu (normal %+.2f %+.2f %+.2f, area %.4g): %.6g %.6g %.4f\n", p, static_cast<double>(n.x),
                static_cast<double>(n.y), static_cast<double>(n.z), static_cast<double>(h.Area(static_cast<uint32_t>(p))),
                per_polygon[p].model, per_polygon[p].exact_b, per_polygon[p].model / per_polygon[p].exact_b);
  }
  return 0;
}
