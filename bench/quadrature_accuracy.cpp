// The near-field form factor's accuracy against its cost, per quadrature
// setting (issue 16: speed against error). The pairs are the ones that send
// FormFactor() to the adaptive quadrature in a furnished hall: a small face
// standing on a floor (a table's foot, a box's side), a wall meeting a floor
// along an edge or at a small gap, a face hovering just above a floor (a
// shelf's underside), in both directions. Each is scored against the
// adaptive quadrature alone over the whole receiver, run far tighter
// (rel_tol 1e-8, no fixed rules). Not Google Benchmark: it
// counts point-kernel evaluations, which are the cost and are exact.
//
//   build/bench/quadrature_accuracy [pairs (default 3000)]
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "geometry/polygon.h"
#include "transport/form_factor.h"
#include "util/random.h"

namespace hrad {
namespace {

using Quad = std::array<glm::vec3, 4>;

struct Pair {
  Quad receiver, emitter;
};

// A rectangle with corners c +- a +- b, wound so that its normal is a x b.
Quad Rect(glm::vec3 c, glm::vec3 a, glm::vec3 b) { return {c - a - b, c + a - b, c + a + b, c - a + b}; }

glm::vec3 Horizontal(float angle) { return {std::cos(angle), 0.f, std::sin(angle)}; }

// One pair of the kinds above; the floor faces up (+y).
Pair Draw(Rng& rng, int kind) {
  const float pi = 3.14159265f;
  const float lx = 0.5f + 2.5f * rng.Uniform(), lz = 0.5f + 2.5f * rng.Uniform();
  const Quad floor = Rect({0, 0, 0}, {0.5f * lx, 0, 0}, {0, 0, -0.5f * lz});  // normal +y
  const glm::vec3 spot(lx * (rng.Uniform() - 0.5f) * 0.9f, 0.f, lz * (rng.Uniform() - 0.5f) * 0.9f);
  const float s = 0.01f + 0.3f * rng.Uniform();  // a small face's size
  const glm::vec3 dir = Horizontal(2 * pi * rng.Uniform()), side = Horizontal(2 * pi * rng.Uniform() + 0.5f * pi);
  switch (kind) {
    case 0: {  // a small vertical face standing on the floor, facing `dir`
      const glm::vec3 t = glm::normalize(glm::cross(glm::vec3(0, 1, 0), dir));
      return {floor, Rect(spot + glm::vec3(0, 0.5f * s, 0), 0.5f * s * t, glm::vec3(0, 0.5f * s, 0))};
    }
    case 1: {  // a wall along the floor's edge, touching or a small gap above
      const float gap = rng.Uniform() < 0.5f ? 0.f : 1e-3f * std::pow(100.f, rng.Uniform());
      const float h = 0.5f + 2.f * rng.Uniform();
      // The floor's edge at x = lx / 2, the wall facing -x.
      return {floor, Rect({0.5f * lx, gap + 0.5f * h, 0}, {0, 0, 0.5f * lz}, {0, 0.5f * h, 0})};
    }
    default: {  // a small face hovering above the floor, facing down
      const float height = 1e-3f * std::pow(100.f, rng.Uniform());
      const glm::vec3 t = glm::normalize(glm::cross(glm::vec3(0, 1, 0), side));
      return {floor, Rect(spot + glm::vec3(0, height, 0), 0.5f * s * t, 0.5f * s * side)};
    }
  }
}

struct Setting {
  const char* name;
  int order;
  double rel_tol;
};

int Main(int argc, char** argv) {
  const int pairs = argc > 1 ? std::atoi(argv[1]) : 3000;
  transport::FormFactorOptions tight;
  tight.rel_tol = 1e-8;
  tight.abs_tol = 1e-14;
  tight.max_evaluations = 20000000;
  tight.max_depth = 20;
  tight.graded_rules = false;  // no fixed rule anywhere: the whole receiver adaptively

  // Both directions of each pair, kept where the default goes to the quadrature.
  std::vector<Pair> kept;
  std::vector<double> exact;
  Rng rng(11);
  for (int i = 0; i < pairs; ++i) {
    const Pair p = Draw(rng, i % 3);
    for (int dir = 0; dir < 2; ++dir) {
      const Pair q = dir == 0 ? p : Pair{p.emitter, p.receiver};
      const transport::FormFactorResult d = transport::FormFactor(q.receiver, q.emitter);
      if (d.rule_order != 0 || d.far_field || d.evaluations == 0) continue;  // a fixed rule, the far field or nothing facing
      kept.push_back(q);
      exact.push_back(transport::FormFactor(q.receiver, q.emitter, tight).value);
    }
  }
  std::printf("%zu pairs that use the adaptive quadrature (of %d drawn, both directions)\n\n", kept.size(), 2 * pairs);
  std::printf("| order | rel_tol | evaluations | / default | power error | power bias | p50 rel | p99 rel | worst rel |\n");
  std::printf("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  double default_evaluations = 0.0;
  for (int order : {4, 3, 2}) {
    for (double rel_tol : {1e-3, 3e-3, 1e-2}) {
      transport::FormFactorOptions o;
      o.order = order;
      o.rel_tol = rel_tol;
      double evaluations = 0.0, abs_err = 0.0, signed_err = 0.0, power = 0.0;
      std::vector<double> rel;
      for (size_t i = 0; i < kept.size(); ++i) {
        const transport::FormFactorResult r = transport::FormFactor(kept[i].receiver, kept[i].emitter, o);
        evaluations += r.evaluations;
        const double area = geometry::Area(kept[i].receiver);
        abs_err += std::abs(r.value - exact[i]) * area;
        signed_err += (r.value - exact[i]) * area;
        power += exact[i] * area;
        if (exact[i] > 1e-6) rel.push_back(std::abs(r.value - exact[i]) / exact[i]);
      }
      if (order == 4 && rel_tol == 1e-3) default_evaluations = evaluations;
      std::sort(rel.begin(), rel.end());
      auto pct = [&](double q) { return rel.empty() ? 0.0 : rel[static_cast<size_t>(q * static_cast<double>(rel.size() - 1))]; };
      std::printf("| %d | %.0e | %.4g | %.2f | %.2e | %+.2e | %.1e | %.1e | %.1e |\n", order, rel_tol, evaluations,
                  evaluations / default_evaluations, abs_err / power, signed_err / power, pct(0.5), pct(0.99),
                  rel.empty() ? 0.0 : rel.back());
    }
  }
  return 0;
}

}  // namespace
}  // namespace hrad

int main(int argc, char** argv) { return hrad::Main(argc, argv); }
