// morphpack: PLY (ASCII and binary) and Draco .drc readers, both through Draco's own decoders.
//
// A vertex of the resulting Mesh is a Draco point index, and faces are Draco's faces. Draco may
// reorder and deduplicate points (edgebreaker coding does), so the same model read from a .ply
// and from a .drc need not list its vertices in the same order.
#pragma once

#include <cstdint>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/status.h"

namespace morphpack {

/// Decodes a PLY file with draco::PlyDecoder. Attributes: POSITION (3 components), NORMAL (3),
/// COLOR (3 or 4; 8-bit colours are normalized to [0, 1], 16-bit to [0, 1] as well),
/// TEX_COORD (2), GENERIC (1..4, as custom "_GENERIC<k>"). kInvalidInput when Draco refuses the
/// file or a value is NaN/Inf (naming the vertex).
Result<Mesh> readPly(const std::vector<uint8_t>& bytes);

/// Decodes a Draco bitstream (mesh or point cloud; a point cloud has no faces) with
/// draco::Decoder. Attributes as for readPly.
Result<Mesh> readDrc(const std::vector<uint8_t>& bytes);

}  // namespace morphpack
