/* ----------------------------------------------------------------------
   mesocontact: reading STL files (luding_stl.h)
------------------------------------------------------------------------- */

#include "luding_stl.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <sstream>

using namespace LAMMPS_NS;
using namespace Luding;

namespace {

std::string describe(const std::string &path, const std::string &what)
{
  return "mesh file '" + path + "': " + what;
}

// the coordinates of the facets (and their stored normals), scaled, each
// checked to be finite; false with `error` set otherwise
bool check_finite(const std::string &path, StlFile &stl)
{
  for (size_t k = 0; k < stl.corners.size(); k++)
    if (!std::isfinite(stl.corners[k])) {
      stl.error = describe(path, "facet " + std::to_string(k / 9 + 1) +
                               " has a coordinate that is not a finite number");
      return false;
    }
  return true;
}

void read_binary(const std::string &bytes, double scale, StlFile &stl)
{
  uint32_t n;
  memcpy(&n, bytes.data() + 80, 4);
  stl.binary = true;
  stl.corners.resize(9 * (size_t) n);
  stl.normals.resize(3 * (size_t) n);
  for (uint32_t f = 0; f < n; f++) {
    const char *rec = bytes.data() + 84 + 50 * (size_t) f;
    float v[12];    // little-endian float32: normal, three corners
    memcpy(v, rec, sizeof(v));
    for (int k = 0; k < 3; k++) stl.normals[3 * f + k] = v[k];
    for (int k = 0; k < 9; k++) stl.corners[9 * f + k] = scale * (double) v[3 + k];
  }
}

// ASCII: a stream of words; numbers follow "normal" (3) and "vertex" (3)
void read_ascii(const std::string &path, const std::string &bytes, double scale, StlFile &stl)
{
  std::istringstream in(bytes);
  std::string word;
  int line_guess = 0;    // facet count for the messages
  int nvertex = -1;      // vertices of the open facet; -1 outside a facet
  auto number = [&](const char *after, double &value) {
    std::string w;
    if (!(in >> w)) {
      stl.error = describe(path, std::string("the file ends after '") + after + "'");
      return false;
    }
    char *end = nullptr;
    errno = 0;
    value = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end != '\0') {
      stl.error = describe(path, "facet " + std::to_string(line_guess) + ": '" + w +
                               "' after '" + after + "' is not a number");
      return false;
    }
    return true;
  };
  while (in >> word) {
    if (word == "facet") {
      if (nvertex >= 0) {
        stl.error = describe(path, "facet " + std::to_string(line_guess) +
                                 " has no 'endfacet'");
        return;
      }
      line_guess++;
      nvertex = 0;
      std::string normal;
      in >> normal;
      double nv[3] = {0.0, 0.0, 0.0};
      if (normal == "normal")
        for (double &c : nv)
          if (!number("normal", c)) return;
      for (double c : nv) stl.normals.push_back(c);
    } else if (word == "vertex") {
      if (nvertex < 0 || nvertex == 3) {
        stl.error = describe(path, "facet " + std::to_string(line_guess) +
                                 ": a 'vertex' outside a facet or a fourth one");
        return;
      }
      for (int k = 0; k < 3; k++) {
        double c;
        if (!number("vertex", c)) return;
        stl.corners.push_back(scale * c);
      }
      nvertex++;
    } else if (word == "endfacet") {
      if (nvertex != 3) {
        stl.error = describe(path, "facet " + std::to_string(line_guess) + " has " +
                                 std::to_string(std::max(nvertex, 0)) +
                                 " vertices, not 3");
        return;
      }
      nvertex = -1;
    }
    // solid NAME, outer loop, endloop, endsolid NAME: nothing to read
  }
  if (nvertex >= 0)
    stl.error = describe(path, "facet " + std::to_string(line_guess) + " has no 'endfacet'");
}

}    // namespace

StlFile Luding::read_stl(const std::string &path, double scale)
{
  StlFile stl;
  FILE *file = fopen(path.c_str(), "rb");
  if (!file) {
    stl.error = describe(path, std::string("cannot be opened (") + std::strerror(errno) + ")");
    return stl;
  }
  std::string bytes;
  char chunk[65536];
  size_t got;
  while ((got = fread(chunk, 1, sizeof(chunk), file)) > 0) bytes.append(chunk, got);
  const int failed = ferror(file), why = errno;
  fclose(file);
  if (failed) {
    stl.error = describe(path, std::string("cannot be read (") + std::strerror(why) + ")");
    return stl;
  }
  uint32_t n = 0;
  if (bytes.size() >= 84) memcpy(&n, bytes.data() + 80, 4);
  if (bytes.size() >= 84 && bytes.size() == 84 + 50 * (size_t) n) {
    read_binary(bytes, scale, stl);
  } else {
    size_t first = bytes.find_first_not_of(" \t\r\n");
    if (first == std::string::npos || bytes.compare(first, 5, "solid") != 0) {
      stl.error = describe(path, bytes.empty()
                                     ? "is empty"
                                     : "is neither ASCII STL (beginning with 'solid') nor "
                                       "binary STL (84 + 50 n bytes for n facets)");
      return stl;
    }
    read_ascii(path, bytes, scale, stl);
    if (!stl.error.empty()) return stl;
  }
  if (stl.corners.empty()) {
    stl.error = describe(path, "has no facets");
    return stl;
  }
  check_finite(path, stl);
  return stl;
}
