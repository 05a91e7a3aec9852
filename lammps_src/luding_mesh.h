/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: a triangle mesh as a wall (docs/model.md sec. 11.1), the
   geometry alone: no LAMMPS in here.

   TriangleMesh holds the triangles of a mesh (its vertices welded where
   their coordinates agree to 1e-10 of the mesh's size), which triangles share each edge and each
   vertex, which parts of the mesh are flat, and a grid of bins over it.
   It answers two questions:

   - near_triangles(): the triangles a grain may touch while neither it nor
     the mesh moves by more than `margin` (the near-triangle list of a grain,
     built from the bins, so its cost does not grow with the mesh);
   - contacts(): the contacts of a grain with the triangles of such a list:
     the local minima of the distance from the grain's centre to the surface
     it faces, within reach, each once.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_MESH_H
#define LMP_LUDING_MESH_H

#include "luding_triangle.h"

#include <cstdint>
#include <vector>

namespace LAMMPS_NS {
namespace Luding {

  // one contact of a grain with the mesh (in the mesh's own frame)
  struct MeshContact {
    Vec3 point;    // the closest point on the mesh
    Vec3 n;        // unit normal, from the mesh to the grain's centre
    double dist;   // centre to point
    int feature;   // FACE, EDGE or VERTEX
    int tri;       // a triangle it lies on
  };

  class TriangleMesh {
   public:
    // Build from a soup of triangles, 9 coordinates each (corners in order;
    // their right-hand normal is the side grains touch).  Triangles without
    // area are left out; returns how many.
    int build(const std::vector<double> &corners);

    int size() const { return (int) tri.size(); }
    const TriangleGeom &triangle(int t) const { return tri[t]; }

    // the grid of bins; cell is a length of the order of a grain's reach
    void make_bins(double cell);

    // Append to `out`, sorted, the triangles whose contact with a grain at p
    // (reach: radius plus adhesion range) can change while the grain moves
    // by at most `margin` relative to the mesh.  `stamp` is scratch of
    // size() entries, all different from `mark` (the caller counts marks).
    void near_triangles(const Vec3 &p, double reach, double margin, std::vector<int> &out,
                        std::vector<unsigned> &stamp, unsigned mark) const;

    // The contacts of a grain at p with reach `reach` among the triangles
    // cand[0..ncand): at most `maxout` (the deepest), written to `out`;
    // returns their number and adds those left out to `dropped`.
    int contacts(const Vec3 &p, double reach, const int *cand, int ncand, MeshContact *out,
                 int maxout, int &dropped) const;

    // a number that changes when any triangle does (restart files)
    uint64_t fingerprint() const { return print; }
    // the largest distance of a vertex from the line through `point` along
    // the unit vector `axis`
    double largest_distance_from_axis(const Vec3 &point, const Vec3 &axis) const;
    double bytes() const;
    Vec3 lo, hi;    // bounding box

    // two triangles whose normals differ by less than this (radians) and
    // that share an edge are one flat surface (docs/model.md sec. 11.1)
    static constexpr double FLAT_ANGLE = 1.0e-5;

   private:
    std::vector<TriangleGeom> tri;
    std::vector<int> tri_vertex;         // 3 per triangle: welded vertex IDs
    std::vector<int> tri_edge;           // 3 per triangle: edge k joins corners k, k+1
    std::vector<unsigned char> tri_flat; // every edge and vertex of it flat
    std::vector<double> tri_height;      // its smallest height (corner to opposite edge)
    std::vector<Vec3> vertex;
    // which triangles share each edge and each vertex (compressed rows)
    std::vector<int> edge_start, edge_tris, vertex_start, vertex_tris;
    // bins: a regular grid over the bounding box
    double cell = 0.0;
    int nbin[3] = {1, 1, 1};
    std::vector<int> bin_start, bin_tris;
    uint64_t print = 0;

    std::vector<int> soup_vertex;        // while building: the vertex of each corner
    void weld(const std::vector<double> &corners);
    bool is_local_minimum(const Vec3 &p, const Closest &c, int t, double tol2) const;
  };

}    // namespace Luding
}    // namespace LAMMPS_NS

#endif
