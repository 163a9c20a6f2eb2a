// MeshBuilder: boxes, cylinders, spheres and single polygons written into a
// Scene, every face pointing outward from the solid it bounds (counter-
// clockwise seen from outside, scene.h's convention).
//
// Shapes are given in a local frame (a placement on the floor: an origin and
// a turn about the vertical axis) so that furniture can be built once in its
// own coordinates and placed anywhere. Coordinates are computed in double and
// stored as float; sines and cosines come from PortableSinCos, which uses only
// + and *, so the stored bytes do not depend on the C library.
#pragma once

#include <cstdint>

#include <glm/vec3.hpp>

#include "hrad/scene.h"

namespace hrad {

// sin and cos of `angle` (radians) to about 1e-12, from IEEE + and * only.
void PortableSinCos(double angle, double* sin_out, double* cos_out);

// A rigid placement: world = origin + x * XAxis() + y * (0,1,0) + z * ZAxis(),
// with ZAxis = cross(XAxis, up), a proper rotation (windings keep their sense).
struct Frame {
  glm::dvec3 origin{0.0};
  double cos_yaw = 1.0;  // XAxis = (cos_yaw, 0, sin_yaw)
  double sin_yaw = 0.0;

  static Frame At(glm::dvec3 origin) { return Frame{origin, 1.0, 0.0}; }
  // Turned by `yaw` radians: XAxis goes from +x toward +z as yaw grows.
  static Frame Yawed(glm::dvec3 origin, double yaw);
  // Turned by exactly k quarter turns (no rounding): XAxis = +x, +z, -x, -z.
  static Frame QuarterTurns(glm::dvec3 origin, int k);
  glm::dvec3 XAxis() const { return {cos_yaw, 0.0, sin_yaw}; }
  glm::dvec3 ZAxis() const { return {-sin_yaw, 0.0, cos_yaw}; }
  glm::dvec3 ToWorld(glm::dvec3 p) const { return origin + p.x * XAxis() + glm::dvec3(0.0, p.y, 0.0) + p.z * ZAxis(); }
  // The frame `local` expressed in this frame's parent (composition).
  Frame Then(const Frame& local) const;
};

// Faces of an axis-aligned box, as bits: a face that rests on or against
// another surface is left out (it could never be seen and would only be a
// coplanar duplicate).
enum BoxFace : uint32_t {
  kBoxBottom = 1u << 0,  // -y
  kBoxTop = 1u << 1,     // +y
  kBoxMinX = 1u << 2,
  kBoxMaxX = 1u << 3,
  kBoxMinZ = 1u << 4,
  kBoxMaxZ = 1u << 5,
};
// Caps of a vertical cylinder.
enum CylinderCap : uint32_t { kCapNone = 0, kCapBottom = 1u << 0, kCapTop = 1u << 1 };

// Polygon counts of the shapes below (a generator sizes its output with these).
uint32_t BoxPolygonCount(uint32_t omit_faces);
uint32_t CylinderPolygonCount(uint32_t segments, uint32_t caps);
uint32_t SpherePolygonCount(uint32_t segments, uint32_t rings);

class MeshBuilder {
 public:
  explicit MeshBuilder(Scene& scene) : scene_(scene) {}

  void SetFrame(const Frame& frame) { frame_ = frame; }
  const Frame& frame() const { return frame_; }
  Scene& scene() { return scene_; }

  // Adds a vertex given in the local frame; returns its index.
  uint32_t Vertex(glm::dvec3 local);
  // Corners in the local frame, counter-clockwise seen from the front.
  void Quad(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, glm::dvec3 d, uint32_t material);
  void Triangle(glm::dvec3 a, glm::dvec3 b, glm::dvec3 c, uint32_t material);
  // The face of the box [lo, hi] named by one BoxFace bit, facing outward.
  void BoxSide(glm::dvec3 lo, glm::dvec3 hi, BoxFace face, uint32_t material);
  // The box [lo, hi] (local, axis-aligned), faces outward, less `omit_faces`.
  void Box(glm::dvec3 lo, glm::dvec3 hi, uint32_t material, uint32_t omit_faces = 0);
  // A vertical cylinder standing on `base` (the centre of its bottom), its
  // side made of `segments` quads. Each cap is a fan of segments / 2 quads
  // (centre, p_k, p_k+1, p_k+2) when `segments` is even and >= 6 (they are
  // planar and convex), else of `segments` triangles, emitted so that no two
  // consecutive ones share an edge (a glTF reader that merges consecutive
  // coplanar triangle pairs into quads then keeps them as they are).
  void Cylinder(glm::dvec3 base, double radius, double height, uint32_t segments, uint32_t material,
                uint32_t caps);
  // A UV sphere: `segments` around, `rings` from pole to pole: quads (planar
  // isosceles trapezoids, which IsPlanarConvexQuad accepts once rounded to
  // float anywhere within hundreds of metres of the origin) and a fan of
  // triangles at each pole, emitted as the caps' triangles are.
  // REQUIRES: segments >= 3, rings >= 2.
  void Sphere(glm::dvec3 centre, double radius, uint32_t segments, uint32_t rings, uint32_t material);

 private:
  Scene& scene_;
  Frame frame_;
};

}  // namespace hrad
