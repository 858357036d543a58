// morphpack: the front end morph-diff and morph-build share: a base and target meshes (or one
// glTF/GLB that carries targets) in, one target set out, targets read and diffed in parallel.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "morphpack/diff.h"
#include "morphpack/formats/mesh_io.h"
#include "morphpack/target_set.h"
#include "tool.h"

namespace morphpack {

/// The mesh-reading flags of morph-diff, spelled the same in every tool that diffs meshes.
struct DiffFlags {
  std::vector<std::string> inputs;  ///< BASE then TARGET... meshes, or one glTF/GLB with targets
  std::vector<std::string> names;   ///< --name, once per TARGET (default: the file stems)
  std::string channels = "all";     ///< --channels
  std::string format;               ///< --format (default: each file's extension)
  std::string normals = "file";     ///< --normals: "file" or "recompute"
  MeshReadOptions read_options;     ///< --allow-external, --mesh, --primitive
  /// glTF shapes read whole: another primitive of a shape file that moves against the base's by
  /// no more than this (model units; given the base read) is not warned about (morph-build: what
  /// its threshold and error bound drop). None: any move is.
  std::function<double(const BaseFingerprint& base)> other_primitive_tolerance;

  /// Adds the positional inputs, -o/--output (bound to `output`, described by `output_help`),
  /// --name, --channels, --normals, --format, --allow-external, --mesh and --primitive to
  /// `app`, in that order. (--threads is the tool's own: its help says what runs in parallel.)
  void addTo(CLI::App& app, std::string& output, const char* output_help);
};

/// Call first in main() of a tool that reads many meshes in turn: each target's file buffer
/// and parsed mesh (about 1-6 MB) are allocated and freed one after another, so keep freed
/// memory in the heap for the next target instead of mapping and faulting in fresh pages every
/// time (glibc; ICT-FaceKit: about 10 % less wall time; the bytes written do not change).
void keepFreedMeshMemory();

/// Work on one target right after its diff, in the worker that diffed it (threshold, quantize).
/// It must depend on the target and its base alone, so that the set is the same for any
/// thread count. A failure is reported naming the target's mesh file.
using TargetStep = std::function<Status(Target& target, const BaseFingerprint& base)>;

/// Work on the set as it is assembled, on the calling thread while the workers read and diff
/// later targets (morph-build encodes each target as soon as it is known). Only for a base and
/// target meshes, not for a single glTF/GLB input. A failure is reported naming the base's or
/// the target's file.
struct DiffObserver {
  /// Once the base is read (and its normals recomputed; `set` holds its fingerprint and no
  /// targets yet) and the workers have started.
  std::function<Status(const Mesh& base, const TargetSet& set)> base_read;
  /// Once set.targets[t] is added, for t = 0, 1, ... in input order. Each target stays at its
  /// address, unchanged, until diffInputs returns (and after, while `set` is not changed).
  std::function<Status(const TargetSet& set, size_t t)> target_added;
  /// Called by each worker before it takes the next target, and again while it returns true:
  /// other work to run on the worker's thread first (morph-build: encoding the targets added).
  /// Called from the workers at once; it must be safe to.
  std::function<bool()> lend_thread;
};

/// Reads the base and the targets of `flags.inputs` and diffs each target against the base
/// (`threads` targets at a time, 0 = all cores), running `step` (when set) on each diffed
/// target; or, for a single glTF/GLB input, extracts the targets it carries and runs `step` on
/// each. Warnings, --verbose notes, progress and the first error come in input order, and every
/// file read is recorded for --depfile. `output` is only checked not to be an input.
/// Returns -1 with `set` filled, or the exit code after printing the error. When `base_mesh` is
/// given, it receives the parsed base (empty for a single glTF/GLB input). `observer`, when
/// given, sees the base and each target as they come.
int diffInputs(const Tool& tool, DiffFlags& flags, const std::string& output, unsigned threads,
               const TargetStep& step, TargetSet& set, Mesh* base_mesh = nullptr,
               const DiffObserver* observer = nullptr);

}  // namespace morphpack
