"""Pure mesh geometry over numpy arrays: (V, 3) float positions and (F, 3) int triangles.

One topic per module, numpy in and out, no application types:

* :mod:`.edges` - face edges, edge use counts, welding by position, faces across an edge
* :mod:`.loops` - border loops (pinch-aware), their count, simple loops, loop pairing
* :mod:`.normals` - face and vertex normals
* :mod:`.components` - face components and contact bodies
* :mod:`.quality` - triangle angles, dihedral angles, fold-overs
* :mod:`.isosurface`, :mod:`.trim`, :mod:`.loft`, :mod:`.shadow` - the junction's pieces
* :mod:`.remesh`, :mod:`.unfold`, :mod:`.quads` - graded remeshing, fold repair, quad pairing
* :mod:`.barycentric` - barycentric coordinates of points in triangles
"""
