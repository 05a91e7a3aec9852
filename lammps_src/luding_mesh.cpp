/* ----------------------------------------------------------------------
   mesocontact: a triangle mesh as a wall, the geometry (luding_mesh.h):
   welding and topology, flat parts, bins, near-triangle lists, and the
   contact rule of docs/model.md sec. 11.1
------------------------------------------------------------------------- */

#include "luding_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <unordered_map>

using namespace LAMMPS_NS;
using namespace Luding;

namespace {

// triangles thinner than this (|e1 x e2| against |e1| |e2|) have no area
const double DEGENERATE = 1.0e-12;

// corners closer than this (times the mesh's bounding-box diagonal) are one vertex
const double WELD = 1.0e-10;

// contacts whose points are closer than this (times the reach) are one
const double SAME_POINT = 1.0e-8;

// the flat-list margin for triangles of a flat surface: a centre can be
// this far (times the reach) beyond such a triangle's edge and still have
// its closest point on it (the surface bends by up to FLAT_ANGLE per edge)
const double FLAT_SLACK = 1.0e-2;

inline double dist2(const Vec3 &a, const Vec3 &b)
{
  const Vec3 d = a - b;
  return dot(d, d);
}

uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
  const unsigned char *p = static_cast<const unsigned char *>(data);
  for (size_t k = 0; k < n; k++) {
    h ^= p[k];
    h *= 1099511628211ULL;
  }
  return h;
}

// rows of a compressed adjacency from (key, value) pairs, keys in [0, nkeys)
void compress(int nkeys, const std::vector<std::pair<int, int>> &pairs, std::vector<int> &start,
              std::vector<int> &values)
{
  start.assign(nkeys + 1, 0);
  for (const auto &kv : pairs) start[kv.first + 1]++;
  for (int k = 0; k < nkeys; k++) start[k + 1] += start[k];
  values.resize(pairs.size());
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (const auto &kv : pairs) values[fill[kv.first]++] = kv.second;
}

}    // namespace

/* ----------------------------------------------------------------------
   welding: each corner joins the first vertex within WELD of it (a grid of
   cells of that size, searched in the 27 cells around the corner)
------------------------------------------------------------------------- */

void TriangleMesh::weld(const std::vector<double> &corners)
{
  const size_t n = corners.size() / 3;
  Vec3 l = {INFINITY, INFINITY, INFINITY}, h = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t k = 0; k < n; k++) {
    const double *c = &corners[3 * k];
    l = {std::min(l.x, c[0]), std::min(l.y, c[1]), std::min(l.z, c[2])};
    h = {std::max(h.x, c[0]), std::max(h.y, c[1]), std::max(h.z, c[2])};
  }
  const double diag = std::sqrt(dist2(h, l));
  const double tol = WELD * (diag > 0.0 ? diag : 1.0);
  auto cell = [&](double x, double lo) { return (long long) std::floor((x - lo) / tol); };
  auto key = [](long long i, long long j, long long k) {
    return (uint64_t) ((i * 73856093LL) ^ (j * 19349663LL) ^ (k * 83492791LL));
  };
  std::unordered_map<uint64_t, std::vector<int>> grid;
  vertex.clear();
  soup_vertex.assign(n, -1);
  for (size_t k = 0; k < n; k++) {
    const Vec3 p = {corners[3 * k], corners[3 * k + 1], corners[3 * k + 2]};
    const long long i = cell(p.x, l.x), j = cell(p.y, l.y), m = cell(p.z, l.z);
    int found = -1;
    for (long long di = -1; di <= 1 && found < 0; di++)
      for (long long dj = -1; dj <= 1 && found < 0; dj++)
        for (long long dm = -1; dm <= 1 && found < 0; dm++) {
          auto it = grid.find(key(i + di, j + dj, m + dm));
          if (it == grid.end()) continue;
          for (int v : it->second)
            if (dist2(vertex[v], p) <= tol * tol) {
              found = v;
              break;
            }
        }
    if (found < 0) {
      found = (int) vertex.size();
      vertex.push_back(p);
      grid[key(i, j, m)].push_back(found);
    }
    soup_vertex[k] = found;
  }
}

/* ----------------------------------------------------------------------
   the mesh from a soup of corners: triangles, welded vertices, edges and
   which of them are flat
------------------------------------------------------------------------- */

int TriangleMesh::build(const std::vector<double> &corners)
{
  const int nsoup = (int) (corners.size() / 9);
  print = 14695981039346656037ULL;
  print = fnv1a(print, corners.data(), corners.size() * sizeof(double));

  // weld: corners closer than WELD (times the size of the mesh) are one vertex,
  // so that triangles that share an edge share it even where their corners were
  // computed apart by round-off; the triangles are made from the welded corners
  weld(corners);
  tri.clear();
  std::vector<int> tv;
  for (int s = 0; s < nsoup; s++) {
    const int *v = &soup_vertex[3 * s];
    TriangleGeom g;
    if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0] ||
        !make_triangle(vertex[v[0]], vertex[v[1]], vertex[v[2]], DEGENERATE, g))
      continue;
    tri.push_back(g);
    tv.insert(tv.end(), v, v + 3);
  }
  const int ntri = (int) tri.size();
  tri_vertex = tv;
  soup_vertex.clear();
  soup_vertex.shrink_to_fit();
  const int nvert = (int) vertex.size();

  // edges: corners k, k+1 of each triangle, keyed by the sorted vertex pair
  struct Half {
    int lo, hi, t, k;
  };
  std::vector<Half> halves;
  halves.reserve(3 * ntri);
  for (int t = 0; t < ntri; t++)
    for (int k = 0; k < 3; k++) {
      const int a = tri_vertex[3 * t + k], b = tri_vertex[3 * t + (k + 1) % 3];
      halves.push_back({std::min(a, b), std::max(a, b), t, k});
    }
  std::sort(halves.begin(), halves.end(), [](const Half &x, const Half &y) {
    return x.lo != y.lo ? x.lo < y.lo : (x.hi != y.hi ? x.hi < y.hi : x.t < y.t);
  });
  tri_edge.assign(3 * ntri, -1);
  std::vector<std::pair<int, int>> edge_pairs;
  std::vector<unsigned char> edge_flat;
  for (size_t k = 0; k < halves.size();) {
    size_t end = k;
    while (end < halves.size() && halves[end].lo == halves[k].lo && halves[end].hi == halves[k].hi)
      end++;
    const int e = (int) edge_flat.size();
    for (size_t m = k; m < end; m++) {
      tri_edge[3 * halves[m].t + halves[m].k] = e;
      edge_pairs.push_back({e, halves[m].t});
    }
    // flat: two triangles, oriented alike (they run along the edge in
    // opposite directions) and with normals closer than FLAT_ANGLE
    bool flat = false;
    if (end - k == 2) {
      const Half &h0 = halves[k], &h1 = halves[k + 1];
      const bool fwd0 = tri_vertex[3 * h0.t + h0.k] == h0.lo;
      const bool fwd1 = tri_vertex[3 * h1.t + h1.k] == h1.lo;
      const Vec3 &n0 = tri[h0.t].n, &n1 = tri[h1.t].n;
      const Vec3 m = cross(n0, n1);
      flat = (fwd0 != fwd1) && dot(n0, n1) > 0.0 && dot(m, m) < FLAT_ANGLE * FLAT_ANGLE;
    }
    edge_flat.push_back(flat);
    k = end;
  }
  const int nedge = (int) edge_flat.size();
  compress(nedge, edge_pairs, edge_start, edge_tris);

  std::vector<std::pair<int, int>> vertex_pairs;
  vertex_pairs.reserve(3 * ntri);
  for (int t = 0; t < ntri; t++)
    for (int k = 0; k < 3; k++) vertex_pairs.push_back({tri_vertex[3 * t + k], t});
  compress(nvert, vertex_pairs, vertex_start, vertex_tris);

  // a vertex is flat when every edge at it is; a triangle when its corners are
  std::vector<unsigned char> vertex_flat(nvert, 1);
  for (int t = 0; t < ntri; t++)
    for (int k = 0; k < 3; k++)
      if (!edge_flat[tri_edge[3 * t + k]]) {
        vertex_flat[tri_vertex[3 * t + k]] = 0;
        vertex_flat[tri_vertex[3 * t + (k + 1) % 3]] = 0;
      }
  tri_height.assign(ntri, 0.0);
  for (int t = 0; t < ntri; t++) {
    const TriangleGeom &g = tri[t];
    const double area2 = std::sqrt(dot(cross(g.e1, g.e2), cross(g.e1, g.e2)));
    const Vec3 e3 = g.c - g.b;
    const double longest = std::sqrt(std::max({dot(g.e1, g.e1), dot(g.e2, g.e2), dot(e3, e3)}));
    tri_height[t] = area2 / longest;
  }
  tri_flat.assign(ntri, 0);
  for (int t = 0; t < ntri; t++)
    tri_flat[t] = vertex_flat[tri_vertex[3 * t]] && vertex_flat[tri_vertex[3 * t + 1]] &&
        vertex_flat[tri_vertex[3 * t + 2]];

  lo = {INFINITY, INFINITY, INFINITY};
  hi = {-INFINITY, -INFINITY, -INFINITY};
  for (const Vec3 &v : vertex) {
    lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z)};
    hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z)};
  }
  return nsoup - ntri;
}

double TriangleMesh::largest_distance_from_axis(const Vec3 &point, const Vec3 &axis) const
{
  double far2 = 0.0;
  for (const Vec3 &v : vertex) {
    Vec3 d = v - point;
    d = d - dot(d, axis) * axis;
    far2 = std::max(far2, dot(d, d));
  }
  return std::sqrt(far2);
}

/* ----------------------------------------------------------------------
   bins: each triangle is listed in every cell its bounding box overlaps
------------------------------------------------------------------------- */

void TriangleMesh::make_bins(double cell_hint)
{
  const int ntri = size();
  double extent = 0.0;    // mean largest side of the triangles' boxes
  for (const TriangleGeom &g : tri) {
    const double bx = std::max({g.a.x, g.b.x, g.c.x}) - std::min({g.a.x, g.b.x, g.c.x});
    const double by = std::max({g.a.y, g.b.y, g.c.y}) - std::min({g.a.y, g.b.y, g.c.y});
    const double bz = std::max({g.a.z, g.b.z, g.c.z}) - std::min({g.a.z, g.b.z, g.c.z});
    extent += std::max({bx, by, bz});
  }
  extent /= std::max(ntri, 1);
  cell = std::max(extent, 0.5 * cell_hint);
  const double span[3] = {hi.x - lo.x, hi.y - lo.y, hi.z - lo.z};
  if (!(cell > 0.0)) cell = std::max({span[0], span[1], span[2], 1.0});
  // no more cells than a few per triangle
  const double most = 8.0 * ntri + 64.0;
  for (;;) {
    double count = 1.0;
    for (int d = 0; d < 3; d++) {
      nbin[d] = std::max(1, (int) std::ceil(span[d] / cell));
      count *= nbin[d];
    }
    if (count <= most) break;
    cell *= 1.25;
  }
  auto index = [&](double x, double l, int d) {
    return std::min(nbin[d] - 1, std::max(0, (int) std::floor((x - l) / cell)));
  };
  std::vector<std::pair<int, int>> pairs;
  for (int t = 0; t < ntri; t++) {
    const TriangleGeom &g = tri[t];
    const int i0 = index(std::min({g.a.x, g.b.x, g.c.x}), lo.x, 0);
    const int i1 = index(std::max({g.a.x, g.b.x, g.c.x}), lo.x, 0);
    const int j0 = index(std::min({g.a.y, g.b.y, g.c.y}), lo.y, 1);
    const int j1 = index(std::max({g.a.y, g.b.y, g.c.y}), lo.y, 1);
    const int k0 = index(std::min({g.a.z, g.b.z, g.c.z}), lo.z, 2);
    const int k1 = index(std::max({g.a.z, g.b.z, g.c.z}), lo.z, 2);
    for (int i = i0; i <= i1; i++)
      for (int j = j0; j <= j1; j++)
        for (int k = k0; k <= k1; k++) pairs.push_back({(k * nbin[1] + j) * nbin[0] + i, t});
  }
  compress(nbin[0] * nbin[1] * nbin[2], pairs, bin_start, bin_tris);
}

/* ----------------------------------------------------------------------
   the near-triangle list of a grain at p: every triangle within reach +
   margin that the grain does not face from behind by more than margin;
   of a flat surface only the triangles within margin of the foot (another
   triangle of that surface cannot hold the closest point in that time)
------------------------------------------------------------------------- */

void TriangleMesh::near_triangles(const Vec3 &p, double reach, double margin,
                                  std::vector<int> &out, std::vector<unsigned> &stamp,
                                  unsigned mark) const
{
  const double r = reach + margin;
  if (p.x + r < lo.x || p.x - r > hi.x || p.y + r < lo.y || p.y - r > hi.y || p.z + r < lo.z ||
      p.z - r > hi.z)
    return;
  auto range = [&](double x, double l, int d, int &a, int &b) {
    a = std::min(nbin[d] - 1, std::max(0, (int) std::floor((x - r - l) / cell)));
    b = std::min(nbin[d] - 1, std::max(0, (int) std::floor((x + r - l) / cell)));
  };
  int i0, i1, j0, j1, k0, k1;
  range(p.x, lo.x, 0, i0, i1);
  range(p.y, lo.y, 1, j0, j1);
  range(p.z, lo.z, 2, k0, k1);
  const size_t first = out.size();
  const double flat_reach = margin + FLAT_SLACK * reach;
  for (int k = k0; k <= k1; k++)
    for (int j = j0; j <= j1; j++)
      for (int i = i0; i <= i1; i++) {
        const int b = (k * nbin[1] + j) * nbin[0] + i;
        for (int m = bin_start[b]; m < bin_start[b + 1]; m++) {
          const int t = bin_tris[m];
          if (stamp[t] == mark) continue;
          stamp[t] = mark;
          const Closest c = closest_point(tri[t], p);
          if (!(c.plane > -margin) || !(c.dist < r)) continue;
          if (tri_flat[t] && c.feature != FACE) {
            const double inplane2 = c.dist * c.dist - c.plane * c.plane;
            if (inplane2 > flat_reach * flat_reach) continue;
          }
          out.push_back(t);
        }
      }
  std::sort(out.begin() + first, out.end());
}

/* ----------------------------------------------------------------------
   An edge or vertex is where the closest point of triangle t lies; it is a
   contact of its own only if it is a local minimum of the distance over the
   surface the grain faces: every other triangle at that edge or vertex that
   the grain faces has its closest point there too.  (On a flat or convex
   surface a neighbour whose own closest point lies elsewhere is nearer.)
------------------------------------------------------------------------- */

bool TriangleMesh::is_local_minimum(const Vec3 &p, const Closest &c, int t, double tol2) const
{
  int from, to;
  const int *list;
  if (c.feature == EDGE) {
    const int e = tri_edge[3 * t + c.index];
    from = edge_start[e], to = edge_start[e + 1];
    list = edge_tris.data();
  } else {
    const int v = tri_vertex[3 * t + c.index];
    from = vertex_start[v], to = vertex_start[v + 1];
    list = vertex_tris.data();
  }
  for (int m = from; m < to; m++) {
    const int u = list[m];
    if (u == t) continue;
    const Closest cu = closest_point(tri[u], p);
    if (cu.plane > 0.0 && dist2(cu.point, c.point) > tol2) return false;
  }
  return true;
}

/* ----------------------------------------------------------------------
   the contacts of a grain at p: faces whose foot is on them, then edges and
   vertices that are local minima; points that coincide are one contact;
   only triangles the centre is in front of count
------------------------------------------------------------------------- */

int TriangleMesh::contacts(const Vec3 &p, double reach, const int *cand, int ncand,
                           MeshContact *out, int maxout, int &dropped) const
{
  const int CAP = 32;
  MeshContact found[CAP];
  int nfound = 0;
  struct Pending {
    Closest c;
    int t;
  } pending[CAP];
  int npending = 0;
  const double tol = SAME_POINT * reach, tol2 = tol * tol;
  auto seen = [&](const Vec3 &q) {
    for (int k = 0; k < nfound; k++)
      if (dist2(found[k].point, q) <= tol2) return true;
    return false;
  };

  // a triangle of a flat surface whose foot is farther outside than this
  // cannot hold a contact: a neighbour on the surface holds it (near_triangles)
  const double flat_reach = FLAT_SLACK * reach;
  for (int m = 0; m < ncand; m++) {
    const int t = cand[m];
    const TriangleGeom &g = tri[t];
    const Foot f = foot_of(g, p);
    if (!(f.s > 0.0) || !(f.s < reach)) continue;    // behind, or beyond reach
    if (f.on_face()) {
      const Vec3 q = p - f.s * g.n;
      if (!seen(q) && nfound < CAP) found[nfound++] = {q, g.n, f.s, FACE, t};
      continue;
    }
    if (tri_flat[t] && f.outside() * tri_height[t] < -flat_reach) continue;
    const Closest c = closest_on_boundary(g, p, f.s);
    if (!(c.dist < reach)) continue;
    if (npending < CAP) pending[npending++] = {c, t};
  }
  // a face contact already found on a triangle at this edge or vertex decides
  // the local-minimum test at once (its closest point is elsewhere)
  const int nfaces = nfound;
  auto refuted_by_face = [&](const Closest &c, int t) {
    const int v0 = tri_vertex[3 * t + c.index];
    const int v1 = (c.feature == EDGE) ? tri_vertex[3 * t + (c.index + 1) % 3] : v0;
    for (int k = 0; k < nfaces; k++) {
      const int *w = &tri_vertex[3 * found[k].tri];
      const bool has0 = w[0] == v0 || w[1] == v0 || w[2] == v0;
      const bool has1 = w[0] == v1 || w[1] == v1 || w[2] == v1;
      if (has0 && has1 && dist2(found[k].point, c.point) > tol2) return true;
    }
    return false;
  };
  for (int m = 0; m < npending; m++) {
    const Closest &c = pending[m].c;
    if (seen(c.point) || !(c.dist > 0.0)) continue;
    if (nfaces && refuted_by_face(c, pending[m].t)) continue;
    if (!is_local_minimum(p, c, pending[m].t, tol2)) continue;
    if (nfound < CAP)
      found[nfound++] = {c.point, (1.0 / c.dist) * (p - c.point), c.dist, c.feature,
                         pending[m].t};
  }

  // more than the caller keeps: the deepest
  if (nfound > maxout) {
    std::partial_sort(found, found + maxout, found + nfound,
                      [](const MeshContact &a, const MeshContact &b) { return a.dist < b.dist; });
    dropped += nfound - maxout;
    nfound = maxout;
  }
  for (int k = 0; k < nfound; k++) out[k] = found[k];
  return nfound;
}

double TriangleMesh::bytes() const
{
  return (double) tri.size() * (sizeof(TriangleGeom) + sizeof(double)) +
      (double) (tri_vertex.size() + tri_edge.size()) * sizeof(int) + (double) tri_flat.size() +
      (double) vertex.size() * sizeof(Vec3) +
      (double) (edge_start.size() + edge_tris.size() + vertex_start.size() +
                vertex_tris.size() + bin_start.size() + bin_tris.size()) *
      sizeof(int);
}
