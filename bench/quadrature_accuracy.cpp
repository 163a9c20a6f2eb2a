// The near-field form factor's accuracy against its cost, per quadrature
// setting (issue 16: speed against error). The pairs are the ones that send
// FormFactor() to the adaptive quadrature in a furnished hall: a small face
// standing on a floor (a table's foot, a box's side), a wall meeting a floor
// along an edge or at a small gap, a face hovering just above a floor (a
// shelf's underside), a face leaning on the floor, a triangle standing on a
// corner, in both directions. Each is scored against the adaptive
// quadrature alone over the whole of the smaller polygon (see below), run
// far tighter (rel_tol 1e-8, no fixed rules). Not Google Benchmark: it
// counts point-kernel evaluations (exact; the contour's edge integrals a
// quarter each) and times each setting's pass over the same pairs
// (microseconds a pair: compare them within one run).
//
//   build/bench/quadrature_accuracy [pairs (default 3000)]
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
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
    case 3: {  // a face leaning on the floor along its lower edge, tilted 5-80 degrees off the vertical
      const glm::vec3 t = glm::normalize(glm::cross(glm::vec3(0, 1, 0), dir));
      const float tilt = (5.f + 75.f * rng.Uniform()) * pi / 180.f;
      const glm::vec3 up = std::cos(tilt) * glm::vec3(0, 1, 0) - std::sin(tilt) * dir;  // leaning away from `dir`
      const float h = 0.05f + 0.5f * rng.Uniform();
      return {floor, Rect(spot + 0.5f * h * up, 0.5f * s * t, 0.5f * h * up)};
    }
    case 4: {  // a triangle standing on one corner, its plane turned at random
      const glm::vec3 a = glm::normalize(glm::vec3(rng.Uniform() - 0.5f, 0.2f + rng.Uniform(), rng.Uniform() - 0.5f));
      const glm::vec3 b = glm::normalize(glm::vec3(rng.Uniform() - 0.5f, 0.2f + rng.Uniform(), rng.Uniform() - 0.5f));
      const float la = 0.02f + 0.4f * rng.Uniform(), lb = 0.02f + 0.4f * rng.Uniform();
      Quad tri{spot, spot + la * a, spot + lb * b, spot + lb * b};  // a triangle as a quad with its last corner repeated
      return {floor, tri};
    }
    default: {  // a small face hovering above the floor, facing down
      const float height = 1e-3f * std::pow(100.f, rng.Uniform());
      const glm::vec3 t = glm::normalize(glm::cross(glm::vec3(0, 1, 0), side));
      return {floor, Rect(spot + glm::vec3(0, height, 0), 0.5f * s * t, 0.5f * s * side)};
    }
  }
}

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
    const Pair p = Draw(rng, i % 5);
    for (int dir = 0; dir < 2; ++dir) {
      const Pair q = dir == 0 ? p : Pair{p.emitter, p.receiver};
      const transport::FormFactorResult d = transport::FormFactor(q.receiver, q.emitter);
      if (d.rule_order != 0 || d.far_field || d.evaluations == 0) continue;  // a fixed rule, the far field or nothing facing
      kept.push_back(q);
      // Over the smaller of the two, through reciprocity (A_R F_RE = A_E F_ER):
      // over a floor, the quadrature steps over the thin layer along a face
      // standing on it (1% low at 1e-8, two hundred million kernels in),
      // while over the face the kernel is smooth but at one edge.
      const double area_r = geometry::Area(q.receiver), area_e = geometry::Area(q.emitter);
      exact.push_back(area_r <= area_e ? transport::FormFactor(q.receiver, q.emitter, tight).value
                                       : transport::FormFactor(q.emitter, q.receiver, tight).value * area_e / area_r);
    }
  }
  std::printf("%zu pairs that use the adaptive quadrature (of %d drawn, both directions)\n\n", kept.size(), 2 * pairs);
  std::printf("| near field | evaluations | / quadrature's default | us a pair | power error | power bias | p50 rel | p99 rel | worst rel |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  struct Setting {
    bool contour;
    int order;
    double rel_tol;
  };
  std::vector<Setting> settings;  // the quadrature's (the link's, 4 and 3e-3, second), then the contour's
  for (int order : {4, 3, 2})
    for (double rel_tol : {1e-3, 3e-3, 1e-2}) settings.push_back({false, order, rel_tol});
  settings.push_back({true, 4, 3e-3});
  double default_evaluations = 0.0;
  for (const Setting& setting : settings) {
    transport::FormFactorOptions o = transport::FormFactorOptions{};
    o.contour_near_field = setting.contour;
    o.order = setting.order;
    o.rel_tol = setting.rel_tol;
    double evaluations = 0.0, abs_err = 0.0, signed_err = 0.0, power = 0.0;
    std::vector<double> rel;
    std::vector<double> values(kept.size());
    const auto start = std::chrono::steady_clock::now();
    for (size_t i = 0; i < kept.size(); ++i) {
      const transport::FormFactorResult r = transport::FormFactor(kept[i].receiver, kept[i].emitter, o);
      evaluations += r.evaluations;
      values[i] = r.value;
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (size_t i = 0; i < kept.size(); ++i) {
      const double area = geometry::Area(kept[i].receiver);
      abs_err += std::abs(values[i] - exact[i]) * area;
      signed_err += (values[i] - exact[i]) * area;
      power += exact[i] * area;
      if (exact[i] > 1e-6) rel.push_back(std::abs(values[i] - exact[i]) / exact[i]);
    }
    if (!setting.contour && setting.order == 4 && setting.rel_tol == 3e-3) default_evaluations = evaluations;
    std::sort(rel.begin(), rel.end());
    auto pct = [&](double q) { return rel.empty() ? 0.0 : rel[static_cast<size_t>(q * static_cast<double>(rel.size() - 1))]; };
    char name[64];
    if (setting.contour)
      std::snprintf(name, sizeof name, "contour");
    else
      std::snprintf(name, sizeof name, "quadrature, order %d, rel_tol %.0e", setting.order, setting.rel_tol);
    std::printf("| %s | %.4g | %s | %.2f | %.2e | %+.2e | %.1e | %.1e | %.1e |\n", name, evaluations,
                default_evaluations > 0.0 ? std::to_string(evaluations / default_evaluations).substr(0, 4).c_str() : "-",
                1e6 * seconds / static_cast<double>(kept.size()), abs_err / power, signed_err / power, pct(0.5),
                pct(0.99), rel.empty() ? 0.0 : rel.back());
  }
  return 0;
}

}  // namespace
}  // namespace hrad

int main(int argc, char** argv) { return hrad::Main(argc, argv); }
