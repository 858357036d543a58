// morphpack: Wavefront OBJ reader.
#pragma once

#include <cstddef>
#include <string>

#include "morphpack/mesh.h"
#include "morphpack/status.h"

namespace morphpack {

/// Parses OBJ text held in memory (it need not be NUL-terminated).
///
/// A vertex is a `v` line: `v x y z` (a fourth `w` and any vertex colours after xyz are read
/// past and dropped); each coordinate is the correctly rounded float32 of its decimal text.
/// Faces (`f`) keep position indices only; corners may be `v`, `v/vt`, `v//vn` or `v/vt/vn`,
/// faces may have any size >= 3, and negative indices count back from the last element read
/// before the face line. Positive indices may refer to elements defined later in the file.
///
/// Normals: when any face corner references a `vn`, the mesh gets one normal attribute with a
/// value for every position: the `vn` of the first corner (in file order) that references
/// that position together with a normal. Positions no corner gives a normal get (0, 0, 0).
/// Texture coordinates (`vt`) are parsed and their indices checked, but not kept: they are per
/// face corner (UV seams), while a morphpack vertex is a position.
///
/// Accepted syntax: `#` comments (also after a statement), blank lines, spaces and tabs, LF or
/// CRLF line ends, `\` at the end of a line continuing the statement on the next line. The
/// statements `o`, `g`, `s`, `usemtl`, `mtllib`, `l`, `p` and any other keyword are ignored.
///
/// Errors are kInvalidInput with the (1-based) line number of the statement:
/// "line 3: bad number 'abc'", "line 12: face index 40 out of range (file has 30 vertices)",
/// "line 7: vertex 5 has a non-finite coordinate", and "has no vertices" for a file without any
/// `v` line.
Result<Mesh> readObj(const char* data, size_t size);

/// Exactly what readObj(data, size) returns (the mesh, or the error with its message), faster
/// for a file that differs from an OBJ read before only in the numbers of its `v` lines, as a
/// target exported from its base's scene does: `like` is that file's text and `like_mesh` what
/// readObj returned for it. The two texts are compared line by line; when every other line is
/// the same and the `v` lines stand at the same places, only the `v` lines are parsed and the
/// faces and normals are copied from `like_mesh`. Anything else (another line, a continued
/// line, a last line without a line break) is parsed by readObj.
Result<Mesh> readObjLike(const char* data, size_t size, const char* like, size_t like_size,
                         const Mesh& like_mesh);

}  // namespace morphpack
