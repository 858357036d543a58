// morphpack: what every tool shares: CLI set-up, error reporting, target file I/O, progress.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdio>
#include <functional>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "morphpack/formats/mesh_io.h"
#include "morphpack/formats/target_file.h"
#include "morphpack/mesh.h"
#include "morphpack/progress.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"
#include "morphpack/threshold.h"

namespace morphpack {

/// Per-process tool state: its name (for messages) and the verbosity flags.
class Tool {
 public:
  /// Sets the C locale, creates the CLI11 app and adds --quiet, --verbose and --version.
  Tool(const char* name, const char* description);

  CLI::App& app() { return app_; }
  const std::string& name() const { return name_; }
  bool quiet() const { return quiet_; }
  bool verbose() const { return verbose_ && !quiet_; }

  /// Parses argv after expanding response files (`@FILE`: one argument per line, nested up to
  /// 8 deep). Returns -1 to go on, or the exit code to return at once (0 after --help or
  /// --version, 1 for a usage error, printed as `<tool>: error: <message>`, 2 for an unreadable
  /// response file).
  int parse(int argc, char** argv);

  /// Prints `<tool>: error: '<path>': <message>` (or without the path when it is empty) and
  /// returns the status code as the exit code.
  int fail(const std::string& path, const Status& status) const;
  /// Prints `<tool>: error: <message>` and returns 1 (usage).
  int usage(const std::string& message) const;
  /// Prints `<tool>: warning: <message>` unless --quiet.
  void warn(const std::string& message) const;
  /// Prints `<tool>: <message>` on stderr with --verbose.
  void note(const std::string& message) const;

  /// Adds the repeatable option --base-mesh FILE: base meshes for the prediction graphs that a
  /// file packed with --graph faces (format 5.0) derives from its bases' faces. They are read
  /// (readMeshFile, default options) on the first readTargets, and every readTargets passes them
  /// to the reader; a glTF/GLB also gives, for each base of the file being read whose derived
  /// graph needs it, the primitive that base names (its mesh and primitive index), where that
  /// primitive is the base.
  void addBaseMeshOption();
  /// Adds the options of a tool that reads a base mesh and a target file of it (morph-apply,
  /// morph-gltf): --allow-external, --mesh and --primitive into `*options` (a glTF base),
  /// --base, the base of the target file, into `*base_index` (-1: the one the mesh matches), and
  /// --normals file|recompute, the base normals the normal deltas apply to (readBaseAndTargets).
  void addBaseInputOptions(MeshReadOptions* options, int64_t* base_index);
  /// A base mesh and the targets that apply to it (readBaseAndTargets).
  struct BaseAndTargets {
    Mesh mesh;
    TargetSet set;
    uint32_t base = 0;  ///< the base of `set` that `mesh` is (selectBase)
  };
  /// Refuses `out_path` when it is one of the inputs, reads the base mesh `base_path` (with
  /// --normals recompute, replaces its normals as morph-diff does) and hands it over with addBaseMesh (it also gives the graphs of a file packed with --graph faces),
  /// reads the targets `targets_path` and selects the base of the set that the mesh is
  /// (selectBase with `base_index`). `*out` must stay where it is while the tool reads target
  /// files. A glTF/GLB base mesh read with --base N but without --mesh/--primitive is read at
  /// the mesh and primitive that base N records (when the target file is not stdin), and the
  /// file also serves the other bases of a file packed with --graph faces, as --base-mesh
  /// would. Returns -1 to go on, or the exit code to return.
  int readBaseAndTargets(const std::string& base_path, const MeshReadOptions& options,
                         const std::string& targets_path, int64_t base_index, const std::string& out_path,
                         BaseAndTargets* out);
  /// The flags of morph-pack and morph-build that turn a packed-format feature off.
  struct PackFeatures {
    bool no_graph_contexts = false;  ///< --no-graph-contexts: the contexts of formats 2.0 to 5.0
    bool no_shared_tables = false;   ///< --no-shared-tables: every channel its own tables
    bool no_two_references = false;  ///< --no-two-references: never predictor 8
    bool no_plain_payloads = false;  ///< --no-plain-payloads: never format 9.0's plain payloads
    bool no_compact_framing = false;  ///< --no-compact-framing: never format 10.0's payload framing
    bool no_short_plain = false;  ///< --no-short-plain: never format 11.0's short plain payloads
    /// --plain-payloads: asks for the default, kept for scripts that pass it; with
    /// --no-plain-payloads, or where there are no entropy-coded payloads, a usage error.
    bool plain_payloads = false;
    /// The matching WriteOptions fields.
    void applyTo(WriteOptions& wo) const;
    /// Why these flags do not go with the file the tool was asked to write (`block_layout`:
    /// --layout block; `unpacked`: morph-build --plain), for usage(); empty when they do.
    std::string conflict(bool block_layout, bool unpacked) const;
  };
  /// Adds --no-graph-contexts, --no-shared-tables, --no-two-references, --no-plain-payloads and
  /// --plain-payloads into `*features`; `needs_base`: --no-graph-contexts and --no-two-references
  /// apply with --base only (morph-pack), which their help says.
  void addPackFeatureOptions(PackFeatures* features, bool needs_base);
  /// Adds `--graph stored|faces` (default 'stored'), how a packed file holds each base's
  /// prediction graph, into `*mode`; `help` says what it means to the tool.
  void addGraphOption(std::string* mode, const std::string& help);
  /// Hands over a mesh the tool read for another purpose (morph-apply's base, morph-pack's
  /// --base meshes): every later readTargets passes it to the reader as well. Only a pointer is
  /// kept: the mesh must stay where it is, unchanged, while the tool reads target files.
  void addBaseMesh(const Mesh& mesh);

  /// Reads and validates a target file ("-" = stdin), giving the reader the --base-mesh meshes
  /// and those handed over with addBaseMesh (ReadOptions::base_meshes; a file with a prediction
  /// graph derived from a base that none of them matches fails with kUsage). The first call
  /// reads the --base-mesh files; when one of them fails, the status is that mesh's and the
  /// next fail() names the mesh file instead of the path it is given.
  /// `preread`: the file's bytes (or the failure) as an earlier readInput(path) returned them
  /// (not for "-"), so that the file is not read again.
  Result<TargetSet> readTargets(const std::string& path, TargetFileInfo* info = nullptr,
                                Result<std::vector<uint8_t>>* preread = nullptr) const;
  /// Writes a target file atomically ("-" = stdout, never to a terminal).
  Status writeTargets(const std::string& path, const TargetSet& set,
                      const WriteOptions& options = {}) const;
  /// The same from a set the caller gives up (each channel is released once serialized; see
  /// writeTargetFile(TargetSet&&)): lower peak memory for large sets.
  Status writeTargets(const std::string& path, TargetSet&& set,
                      const WriteOptions& options = {}) const;

  /// Reads a whole input file ("-" = stdin) and records it for --depfile.
  Result<std::vector<uint8_t>> readFile(const std::string& path) const;
  /// Reads a mesh file (any format readMesh knows, by its extension), records it and every
  /// file its reader opens (a .gltf's buffers) for --depfile and warns about what the reader
  /// reports. `options.warnings` and `options.files_read` are this function's own.
  Result<Mesh> readMeshFile(const std::string& path, MeshReadOptions options) const;
  /// readMeshFile of a glTF/GLB file for each (mesh index, primitive index) of `primitives`,
  /// reading and parsing the file once (readGltfMeshes): element i is primitives[i]'s mesh or
  /// why it could not be read.
  std::vector<Result<Mesh>> readGltfPrimitives(const std::string& path,
                                               const std::vector<std::pair<uint32_t, uint32_t>>& primitives) const;
  /// True when `path` names a glTF/GLB file by its extension (.gltf or .glb, any case): one whose
  /// primitives readGltfPrimitives can read.
  static bool isGltfPath(const std::string& path);
  /// Records `path` for --depfile as readFile does, for inputs read elsewhere (e.g. by worker
  /// threads with readInput). Not thread-safe: call it from the main thread.
  void recordInput(const std::string& path) const;
  /// Writes an output atomically (see writeOutput) together with the --depfile, if one was asked
  /// for: both are written to temporary files first and put in place together
  /// (StagedOutput::commitAll), so a failure, of either, leaves both files as they were. Refused
  /// where checkNotInput and checkDepfile refuse. A failure about the depfile makes the next
  /// fail() name the depfile.
  Status writeFile(const std::string& path, const void* data, size_t size, bool binary) const;
  /// A further output of a tool that writes several (morph-stats' pictures and page).
  struct ExtraOutput {
    std::string path;
    const void* data = nullptr;
    size_t size = 0;
    bool binary = true;
  };
  /// writeFile with further outputs: the output (`path`; "-" = stdout, printed by `print`, which
  /// returns what printing failed with), its --depfile and every extra are staged first and
  /// put in place all or nothing (StagedOutput::commitAll: stdout and devices are written first,
  /// and a failed rename puts back every file already replaced), so a failure leaves every file
  /// as it was. Two of them
  /// naming one file is kUsage ("is given for two outputs"). The failing file is named by the
  /// next fail() (failed_path_).
  Status writeFiles(const std::string& path, const void* data, size_t size, bool binary,
                    const std::vector<ExtraOutput>& extras, const std::function<Status()>& print = {}) const;
  /// kUsage when `path` (not "-") is the same file as one of the inputs read so far: an output
  /// never replaces an input of another kind (a mesh, a weights file, a target file read by a
  /// tool whose output is not a target file), nor, without allowOutputOverTargets, any input.
  Status checkNotInput(const std::string& path) const;
  /// For the tools that rewrite target files (morph-threshold, morph-quantize, morph-pack,
  /// morph-unpack): the output may replace a target file that readTargets reads (`-o IN`, as
  /// `sed -i` does; every input is read whole before the output is written).
  void allowOutputOverTargets() { output_over_targets_ = true; }
  /// Before parse: `-o -` writes binary data (a target file), so parse refuses it when stdout is
  /// a terminal, before any file is read.
  void outputIsBinary() { binary_output_ = true; }
  /// Why the --depfile cannot be written for the output `target` ("-" = stdout): stdout without
  /// --depfile-target, or a depfile that is the output or one of the inputs read so far (kUsage;
  /// the next fail() names the depfile). Ok without --depfile. Tools whose primary output goes
  /// to stdout call it before they print, and writeDepfile after.
  Status checkDepfile(const std::string& target) const;
  /// Writes the --depfile (if asked for, after checkDepfile) naming `target` as depending on
  /// every input read so far: its rule target is --depfile-target, or `target` when that is
  /// not given.
  Status writeDepfile(const std::string& target) const;

  /// Flushes what the tool printed to stdout: kIo with the reason (a full disk, a closed stdout)
  /// when some of it could not be written, for tools whose output is text on stdout.
  static Status flushStdout();

  /// Replaces the normals of `mesh` (recomputeNormals, as --normals recompute asks) and warns,
  /// about `shown_path`, how many vertices got (0, 0, 0) for having no face of non-zero area.
  void recomputeNormalsOf(Mesh& mesh, const std::string& shown_path) const;

  /// Progress on stderr ("name: what 3/57") only when stderr is a terminal and not --quiet.
  void progress(const char* what, size_t done, size_t total) const;
  /// The same for library work (QuantizeOptions::progress, WriteOptions::progress and the like):
  /// empty, so that the library counts nothing, when progress is not shown.
  Progress progressFn() const;
  /// Ends a progress line still open (done < total) so that the next message starts a line;
  /// fail, usage, warn and note call it.
  void endProgressLine() const;

 private:
  /// A mesh reader's options, whose warnings and extra files the reader reports into.
  struct ReaderReport {
    std::vector<std::string> warnings, files;
    MeshReadOptions into(MeshReadOptions options) {
      options.warnings = &warnings;
      options.files_read = &files;
      return options;
    }
  };
  /// Records the files of `report` for --depfile and warns what it holds, about `path`.
  void reportReader(const std::string& path, const ReaderReport& report) const;
  /// The text of the --depfile for the output `target`.
  std::string depfileText(const std::string& target) const;

  std::string name_;
  CLI::App app_;
  bool quiet_ = false;
  bool verbose_ = false;
  bool progress_enabled_ = false;
  mutable bool progress_open_ = false;  ///< a progress line without its newline is on stderr
  std::string depfile_;
  std::string base_normals_ = "file";  // --normals of addBaseInputOptions
  std::string depfile_target_;
  mutable std::vector<std::string> inputs_;
  mutable bool stdin_read_ = false;  ///< readFile read '-' once already
  bool output_over_targets_ = false;
  bool binary_output_ = false;  // outputIsBinary
  mutable std::vector<std::string> replaceable_inputs_;  // target files, with output_over_targets_
  std::vector<std::string> base_mesh_paths_;     // --base-mesh
  std::vector<std::string> gltf_base_paths_;     // readBaseAndTargets' glTF mesh, for derived graphs
  // --base-mesh glTF files whose plain read failed, with the failure, until a primitive a base
  // names is read from them (readTargets)
  mutable std::vector<std::pair<std::string, Status>> unread_base_meshes_;
  mutable bool base_meshes_read_ = false;         // base_mesh_paths_ read into base_mesh_files_
  mutable std::vector<Mesh> base_mesh_files_;     // the --base-mesh meshes
  // (path, mesh, primitive) of the glTF primitives readTargets has tried for derived graphs.
  mutable std::set<std::tuple<std::string, uint32_t, uint32_t>> gltf_primitives_read_;
  std::vector<const Mesh*> base_meshes_given_;    // addBaseMesh
  // The file the last failure is about when it is not the path fail() is given: a --base-mesh
  // file, or the --depfile.
  mutable std::string failed_path_;
};

/// Formats a number as printf("%.9g") in the C locale (round-trips float32 exactly).
std::string formatFloat(double v);

/// The usage error (exit code, after printing it) of a threshold flag (--position, --normal,
/// --tangent, --other) that is negative or not finite, named as given; -1 when all are fine.
int checkThresholdFlags(const Tool& tool, const ThresholdOptions& options);

}  // namespace morphpack
