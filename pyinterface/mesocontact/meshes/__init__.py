"""Triangle meshes for ``fix wall/gran/luding ... mesh``: STL files (:mod:`.stl`)
and the shapes the scenes and tests build (:mod:`.shapes`)."""

from .shapes import box, cone, disk, drum, grid_square
from .stl import facet_normals, read_stl, write_stl

__all__ = ["box", "cone", "disk", "drum", "grid_square", "facet_normals", "read_stl",
           "write_stl"]
