// morphpack: the --base MESH inputs of morph-pack and morph-quantize (the meshes whose
// prediction graph packed encoding 2.0 uses), read and matched to the bases of a target set.
#pragma once

#include <string>
#include <vector>

#include "morphpack/mesh.h"
#include "morphpack/target_set.h"
#include "tool.h"

namespace morphpack {

/// Reads every mesh of `paths` as a plain read gives it (Tool::readMeshFile, default options),
/// one each, in order, into `out`. Returns -1 on success, else the exit code after printing the
/// error. (morph-pack and morph-quantize read their --base meshes first and hand them to
/// Tool::addBaseMesh, for inputs whose prediction graphs are derived from those meshes.)
/// With `deferred`, a glTF/GLB whose plain read fails (a default primitive of lines) is no
/// error yet: it gets an empty mesh in `out` and its failure in (*deferred)[i] (ok for the
/// others), for readBaseMeshes, which reads the primitives the bases name.
int readMeshFiles(const Tool& tool, const std::vector<std::string>& paths, std::vector<Mesh>& out,
                  std::vector<Status>* deferred = nullptr);

/// Of the meshes of `paths`, `plain[i]` being the plain read of `paths[i]` (readMeshFiles),
/// keeps those that match a base of `bases` (vertex count, position and topology hash), each
/// geometry once, copied into `out`. A glTF/GLB file holds one base per primitive: besides the mesh a
/// plain read gives, every primitive named by a base of `bases` (its source mesh and primitive
/// index) that matches that base is taken (read through Tool::readMeshFile, so --depfile
/// records them), so one path covers a multi-primitive file. Returns -1 on success, else the
/// exit code after printing the error (a file that matches no base: kInvalidInput naming it; one
/// whose plain read failed, `deferred` of readMeshFiles, and none of whose primitives named is a
/// base: that failure).
int readBaseMeshes(const Tool& tool, const std::vector<std::string>& paths, const std::vector<Mesh>& plain,
                   const std::vector<BaseFingerprint>& bases, std::vector<Mesh>& out,
                   const std::vector<Status>* deferred = nullptr);

}  // namespace morphpack
