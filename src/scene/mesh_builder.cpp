#include "scene/mesh_builder.h"

#include <cmath>

namespace hrad {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
}  // namespace

void PortableSinCos(double angle, double* sin_out, double* cos_out) {
  // Reduce to [-pi, pi]; floor is exact in IEEE arithmetic.
  const double x = angle - kTwoPi * std::floor(angle / kTwoPi + 0.5);
  // Taylor series to x^23 / 23!: the first omitted term is below 1e-11 for
  // |x| <= pi, far below float resolution. Only + and * are used, so every
  // IEEE machine computes the same bits.
  const double x2 = x * x;
  double s = 0.0, c = 0.0;
  double term_s = x, term_c = 1.0;
  for (int k = 0; k < 12; ++k) {
    s += term_s;
    c += term_c;
    const double n = 2.0 * k;
    term_s *= -x2 / ((n + 2.0) * (n + 3.0));
    term_c *= -x2 / ((n + 1.0) * (n + 2.0));
  }
  *sin_out = s;
  *cos_out = c;
}

Frame Frame::Yawed(glm::dvec3 origin, double yaw) {
  Frame f;
  f.origin = origin;
  PortableSinCos(yaw, &f.sin_yaw, &f.cos_yaw);
  return f;
}

Frame Frame::QuarterTurns(glm::dvec3 origin, int k) {
  static constexpr double kCos[4] = {1.0, 0.0, -1.0, 0.0};
  static constexpr double kSin[4] = {0.0, 1.0, 0.0, -1.0};
  const int i = ((k % 4) + 4) % 4;
  return Frame{origin, kCos[i], kSin[i]};
}

Frame Frame::Then(const Frame& local) const {
  return Frame{ToWorld(local.origin), cos_yaw * local.cos_yaw - sin_yaw * local.sin_yaw,
               sin_yaw * local.cos_yaw + cos_yaw * local.sin_yaw};
}

uint32_t BoxPolygonCount(uint32_t omit_faces) {
  uint32_t n = 0;
  for (uint32_t bit = 0; bit < 6; ++bit)
    if (!(omit_faces & (1u << bit))) ++n;
  return n;
}

namespace {
// A cap of `segments` is a fan of quads (centre, p_k, p_k+1, p_k+2) when that
// quad is convex and covers the cap exactly: segments even and >= 6 (its angle
// at the centre, 4 pi / segments, is then under pi).
bool QuadCap(uint32_t segments) { return segments % 2 == 0 && segments >= 6; }
uint32_t CapPolygonCount(uint32_t segments) { return QuadCap(segments) ? segments / 2 : segments; }
}  // namespace

uint32_t CylinderPolygonCount(uint32_t segments, uint32_t caps) {
  const uint32_t ncaps = ((caps & kCapBottom) ? 1u : 0u) + ((caps & kCapTop) ? 1u : 0u);
  return segments + ncaps * CapPolygonCount(segments);
}

uint32_t SpherePolygonCount(uint32_t segments, uint32_t rings) { return segments * rings; }

uint32_t MeshBuilder::Vertex(glm::dvec3 local) { return scene_.AddVertex(glm::vec3(frame_.ToWorld(local))); }

void MeshBuilder::Quad(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, glm::dvec3 d, uint32_t material) {
  const uint32_t ia = Vertex(a), ib = Vertex(b), ic = Vertex(c), id = Vertex(d);
  scene_.AddQuad(ia, ib, ic, id, material);
}

void MeshBuilder::Triangle(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, uint32_t material) {
  const uint32_t ia = Vertex(a), ib = Vertex(b), ic = Vertex(c);
  scene_.AddTriangle(ia, ib, ic, material);
}

namespace {
// Corner i of the box [lo, hi]: bit 0 picks x, bit 1 y, bit 2 z.
glm::dvec3 Corner(glm::dvec3 lo, glm::dvec3 hi, int i) {
  return {(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
}
// Corners of each face in BoxFace bit order, counter-clockwise seen from outside.
constexpr int kFaceCorners[6][4] = {
    {0, 1, 5, 4},  // bottom (-y)
    {2, 6, 7, 3},  // top (+y)
    {0, 4, 6, 2},  // -x
    {1, 3, 7, 5},  // +x
    {0, 2, 3, 1},  // -z
    {4, 5, 7, 6},  // +z
};
int FaceIndex(BoxFace face) {
  int i = 0;
  while (!(static_cast<uint32_t>(face) & (1u << i))) ++i;
  return i;
}
}  // namespace

void MeshBuilder::BoxSide(glm::dvec3 lo, glm::dvec3 hi, BoxFace face, uint32_t material) {
  const int* c = kFaceCorners[FaceIndex(face)];
  Quad(Corner(lo, hi, c[0]), Corner(lo, hi, c[1]), Corner(lo, hi, c[2]), Corner(lo, hi, c[3]), material);
}

void MeshBuilder::Box(glm::dvec3 lo, glm::dvec3 hi, uint32_t material, uint32_t omit_faces) {
  // Eight shared corners, so that the box is closed by index as well as by position.
  uint32_t v[8];
  for (int i = 0; i < 8; ++i) v[i] = Vertex(Corner(lo, hi, i));
  for (int f = 0; f < 6; ++f) {
    if (omit_faces & (1u << f)) continue;
    const int* c = kFaceCorners[f];
    scene_.AddQuad(v[c[0]], v[c[1]], v[c[2]], v[c[3]], material);
  }
}

namespace {
// Point at angle index k of n on a circle of radius r in the xz plane, going
// the way that makes (p_k, p_k+1, up) an outward-facing quad: (r cos, -r sin).
glm::dvec3 RingPoint(uint32_t k, uint32_t n, double r, double y) {
  double s, c;
  PortableSinCos(kTwoPi * static_cast<double>(k % n) / static_cast<double>(n), &s, &c);
  return {r * c, y, -r * s};
}

// The i-th triangle of a closed fan of n to emit: even k first, then odd k.
// Fan triangles k and k + 1 share an edge; in this order two consecutive ones
// never do (for n >= 5; a fan of 3 or 4 has no such order).
uint32_t FanOrder(uint32_t i, uint32_t n) {
  const uint32_t evens = (n + 1) / 2;
  return i < evens ? 2 * i : 2 * (i - evens) + 1;
}
}  // namespace

void MeshBuilder::Cylinder(glm::dvec3 base, double radius, double height, uint32_t segments, uint32_t material,
                           uint32_t caps) {
  const uint32_t first = static_cast<uint32_t>(scene_.positions.size());
  for (uint32_t k = 0; k < segments; ++k) {
    Vertex(base + RingPoint(k, segments, radius, 0.0));
    Vertex(base + RingPoint(k, segments, radius, height));
  }
  auto bottom = [&](uint32_t k) { return first + 2 * (k % segments); };
  auto top = [&](uint32_t k) { return first + 2 * (k % segments) + 1; };
  for (uint32_t k = 0; k < segments; ++k)
    scene_.AddQuad(bottom(k), bottom(k + 1), top(k + 1), top(k), material);
  // Caps: quads when QuadCap, else triangles in FanOrder (no two consecutive
  // ones share an edge, so a reader merging triangle pairs keeps them apart).
  if (caps & kCapTop) {
    const uint32_t centre = Vertex(base + glm::dvec3(0.0, height, 0.0));
    if (QuadCap(segments)) {
      for (uint32_t k = 0; k < segments; k += 2) scene_.AddQuad(centre, top(k), top(k + 1), top(k + 2), material);
    } else {
      for (uint32_t i = 0; i < segments; ++i) {
        const uint32_t k = FanOrder(i, segments);
        scene_.AddTriangle(centre, top(k), top(k + 1), material);
      }
    }
  }
  if (caps & kCapBottom) {
    const uint32_t centre = Vertex(base);
    if (QuadCap(segments)) {
      for (uint32_t k = 0; k < segments; k += 2)
        scene_.AddQuad(centre, bottom(k + 2), bottom(k + 1), bottom(k), material);
    } else {
      for (uint32_t i = 0; i < segments; ++i) {
        const uint32_t k = FanOrder(i, segments);
        scene_.AddTriangle(centre, bottom(k + 1), bottom(k), material);
      }
    }
  }
}

void MeshBuilder::Sphere(glm::dvec3 centre, double radius, uint32_t segments, uint32_t rings, uint32_t material) {
  // Ring j (1 .. rings-1) at polar angle pi j / rings from the top pole.
  const uint32_t north = Vertex(centre + glm::dvec3(0.0, radius, 0.0));
  const uint32_t first = static_cast<uint32_t>(scene_.positions.size());
  for (uint32_t j = 1; j < rings; ++j) {
    double s, c;
    PortableSinCos(kPi * static_cast<double>(j) / static_cast<double>(rings), &s, &c);
    for (uint32_t k = 0; k < segments; ++k) Vertex(centre + RingPoint(k, segments, radius * s, radius * c));
  }
  const uint32_t south = Vertex(centre - glm::dvec3(0.0, radius, 0.0));
  auto at = [&](uint32_t j, uint32_t k) { return first + (j - 1) * segments + (k % segments); };
  // Pole fans in FanOrder (adjacent fan triangles are never coplanar, so a
  // reader would not merge them anyway; the order makes sure of it).
  for (uint32_t i = 0; i < segments; ++i) {
    const uint32_t k = FanOrder(i, segments);
    scene_.AddTriangle(at(1, k), at(1, k + 1), north, material);
  }
  // Quads between ring j (upper) and j + 1 (lower): lower pair first, as on a cylinder.
  for (uint32_t j = 1; j + 1 < rings; ++j)
    for (uint32_t k = 0; k < segments; ++k)
      scene_.AddQuad(at(j + 1, k), at(j + 1, k + 1), at(j, k + 1), at(j, k), material);
  for (uint32_t i = 0; i < segments; ++i) {
    const uint32_t k = FanOrder(i, segments);
    scene_.AddTriangle(south, at(rings - 1, k + 1), at(rings - 1, k), material);
  }
}

}  // namespace hrad
