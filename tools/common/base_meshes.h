// morphpack: the --base MESH inputs of morph-pack and morph-quantize (the meshes whose
// prediction graph packed encoding 2.0 uses), read and matched to the bases of a target set.
#pragma once

#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/target_set.h"
#include "tool.h"

namespace morphpack {

/// Reads every mesh of `paths` (through Tool::readMeshFile, so --depfile records them) and
/// keeps those that match a base of `bases` (vertex count, position and topology hash), each
/// geometry once, in `out`. A glTF/GLB file holds one base per primitive: besides the mesh a
/// plain read gives, every primitive named by a base of `bases` (its source mesh and primitive
/// index) that matches that base is taken, so one path covers a multi-primitive file.
/// Returns -1 on success, else the exit code after printing the error (an unreadable mesh, or
/// a file that matches no base: kInvalidInput naming the file).
int readBaseMeshes(const Tool& tool, const std::vector<std::string>& paths,
                   const std::vector<BaseFingerprint>& bases, std::vector<Mesh>& out);

}  // namespace morphpack
