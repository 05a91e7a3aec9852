/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: the closest point of a triangle to a grain's centre, for the
   mesh walls of fix wall/gran/luding (docs/model.md sec. 11.1).

   A triangle is stored with what the test needs: a corner, its two edge
   vectors, its unit normal (right-hand rule on the corner order: the side
   the grains touch) and the dual vectors g1, g2 of the edges (e_i . g_j =
   1 if i == j, else 0; both in the plane), so that the barycentric
   coordinates of the centre's foot on the plane are two dot products.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_TRIANGLE_H
#define LMP_LUDING_TRIANGLE_H

#include "luding_contact.h"

#include <cmath>

namespace LAMMPS_NS {
namespace Luding {

  struct TriangleGeom {
    Vec3 a, b, c;      // the corners
    Vec3 e1, e2;       // the edges b - a and c - a
    Vec3 n;            // unit normal, (e1 x e2) / |e1 x e2|
    Vec3 g1, g2;       // duals of e1, e2 in the plane
  };

  // the geometry of the triangle (a, b, c); false if it has no area
  // (|e1 x e2| <= rel_tol |e1| |e2|: collinear or repeated corners)
  inline bool make_triangle(const Vec3 &a, const Vec3 &b, const Vec3 &c, double rel_tol,
                            TriangleGeom &t)
  {
    t.a = a;
    t.b = b;
    t.c = c;
    t.e1 = b - a;
    t.e2 = c - a;
    const Vec3 m = cross(t.e1, t.e2);
    const double area2 = std::sqrt(dot(m, m));
    const double scale = std::sqrt(dot(t.e1, t.e1) * dot(t.e2, t.e2));
    if (!(area2 > rel_tol * scale) || !std::isfinite(area2)) return false;
    t.n = (1.0 / area2) * m;
    const double g11 = dot(t.e1, t.e1), g12 = dot(t.e1, t.e2), g22 = dot(t.e2, t.e2);
    const double inv_det = 1.0 / (g11 * g22 - g12 * g12);
    t.g1 = inv_det * (g22 * t.e1 - g12 * t.e2);
    t.g2 = inv_det * (g11 * t.e2 - g12 * t.e1);
    return true;
  }

  // what part of the triangle the closest point lies on
  enum Feature { FACE = 0, EDGE = 1, VERTEX = 2 };

  struct Closest {
    Vec3 point;       // the closest point
    double dist;      // its distance to p (for a face: the signed plane distance)
    double plane;     // the signed distance of p to the triangle's plane (> 0 in front)
    int feature;      // FACE, EDGE or VERTEX
    int index;        // edge k (corners k, k+1 mod 3) or corner k; 0 for FACE
  };

  // a foot this far outside (in barycentric units) still counts as on the
  // face: a centre above an edge two coplanar triangles share is then on the
  // face of both, never on neither (round-off), and the two merge
  constexpr double FACE_SLACK = 1.0e-12;

  // the closest point of the segment from q0 to q1 (corners k0, k1) to p
  inline void closest_on_segment(const Vec3 &p, const Vec3 &q0, const Vec3 &q1, int edge, int k0,
                                 int k1, Closest &best)
  {
    const Vec3 e = q1 - q0;
    const double len2 = dot(e, e);
    double t = dot(p - q0, e) / len2;
    int feature = EDGE, index = edge;
    if (!(t > 0.0)) {
      t = 0.0;
      feature = VERTEX;
      index = k0;
    } else if (!(t < 1.0)) {
      t = 1.0;
      feature = VERTEX;
      index = k1;
    }
    const Vec3 c = (feature == VERTEX) ? (t == 0.0 ? q0 : q1) : q0 + t * e;
    const Vec3 d = p - c;
    const double dist = std::sqrt(dot(d, d));
    if (dist < best.dist) best = Closest{c, dist, best.plane, feature, index};
  }

  // the barycentric coordinates (u, v, 1 - u - v) of the foot of p and its
  // signed plane distance s (> 0 in front)
  struct Foot {
    double s, u, v;
    bool on_face() const
    {
      return u >= -FACE_SLACK && v >= -FACE_SLACK && 1.0 - u - v >= -FACE_SLACK;
    }
    // the most negative coordinate (how far outside, in barycentric units)
    double outside() const { return std::fmin(std::fmin(u, v), 1.0 - u - v); }
  };

  inline Foot foot_of(const TriangleGeom &t, const Vec3 &p)
  {
    const Vec3 ap = p - t.a;
    return Foot{dot(ap, t.n), dot(ap, t.g1), dot(ap, t.g2)};
  }

  // the closest point of the boundary of t (its edges and corners) to p
  inline Closest closest_on_boundary(const TriangleGeom &t, const Vec3 &p, double s)
  {
    Closest best{t.a, INFINITY, s, VERTEX, 0};
    closest_on_segment(p, t.a, t.b, 0, 0, 1, best);
    closest_on_segment(p, t.b, t.c, 1, 1, 2, best);
    closest_on_segment(p, t.c, t.a, 2, 2, 0, best);
    return best;
  }

  // the closest point of triangle t to p.  A foot on the face (within
  // FACE_SLACK) gives the signed plane distance, which is negative behind
  // the face; off the face the closest point is on the boundary.
  inline Closest closest_point(const TriangleGeom &t, const Vec3 &p)
  {
    const Foot f = foot_of(t, p);
    if (f.on_face()) return Closest{p - f.s * t.n, f.s, f.s, FACE, 0};
    return closest_on_boundary(t, p, f.s);
  }

}    // namespace Luding
}    // namespace LAMMPS_NS

#endif
