// morphpack: what the Draco-based readers share (ply_drc.cpp, gltf.cpp). Internal to formats/src.
#pragma once

#include <draco/core/status.h>
#include <draco/mesh/mesh.h>

#include <cctype>
#include <cstdint>
#include <memory>
#include <string>

#include "morphpack/status.h"

namespace morphpack {

/// "draco: <message>" from a failed draco::Status: lowercase first letter, no final full stop,
/// the error code when Draco gives no text.
inline std::string dracoMessage(const draco::Status& s) {
  std::string m = s.error_msg_string();
  if (m.empty()) m = "error code " + std::to_string(int(s.code()));
  while (!m.empty() && (m.back() == '.' || m.back() == '\n')) m.pop_back();
  if (!m.empty()) m[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(m[0])));
  return "draco: " + m;
}

/// Decodes a Draco bitstream that must hold a triangle mesh (KHR_draco_mesh_compression), after
/// the same header count check as readDrc. kInvalidInput "draco: ..." otherwise.
Result<std::unique_ptr<draco::Mesh>> decodeDracoMesh(const uint8_t* data, size_t size);

}  // namespace morphpack
