/* -*- c++ -*- ----------------------------------------------------------
   mesocontact: reading STL files (ASCII or binary) for the mesh walls of
   fix wall/gran/luding.  No LAMMPS in here: errors come back as text for
   the caller to raise.
------------------------------------------------------------------------- */

#ifndef LMP_LUDING_STL_H
#define LMP_LUDING_STL_H

#include <string>
#include <vector>

namespace LAMMPS_NS {
namespace Luding {

  struct StlFile {
    std::vector<double> corners;    // 9 per facet, in file order
    std::vector<double> normals;    // 3 per facet, as stored (often zero)
    bool binary = false;
    std::string error;              // empty if the file was read
  };

  // Read `path`, every coordinate multiplied by `scale`.  A file of exactly
  // 84 + 50 n bytes whose header counts n facets is binary; otherwise it
  // must be ASCII ("solid ... facet normal ... outer loop vertex x y z
  // (three times) endloop endfacet ... endsolid").
  StlFile read_stl(const std::string &path, double scale);

}    // namespace Luding
}    // namespace LAMMPS_NS

#endif
