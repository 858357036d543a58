// morphpack: reading inputs and writing outputs safely ("-" = stdin/stdout).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "morphpack/status.h"

namespace morphpack {

/// Reads a whole file, or stdin when `path` is "-". Errors are kIo with the OS reason.
Result<std::vector<uint8_t>> readInput(const std::string& path);
/// The same into `out` (replacing its contents): reusing one buffer for many files keeps its
/// memory, which saves the page faults of a fresh allocation per file.
Status readInputInto(const std::string& path, std::vector<uint8_t>& out);

/// How writeOutput treats its destination.
struct OutputOptions {
  bool binary = true;  ///< refuse to write binary data to a terminal
};

/// Writes `data` to `path` atomically: to a temporary file in the same directory, flushed and
/// renamed over `path` only when everything succeeded (nothing is left behind on failure).
/// "-" writes to stdout (refused for binary data when stdout is a terminal).
Status writeOutput(const std::string& path, const void* data, size_t size,
                   const OutputOptions& options = {});

/// writeOutput in two steps, so that several outputs replace their files only when every one
/// of them could be written: stage() writes the data to a temporary file in the destination's
/// folder, commit() renames it over the destination, and commitAll() puts a group in place all
/// or nothing. "-" and a destination that is a device, FIFO or socket cannot be staged: stage()
/// only checks them and keeps `data`, which must then stay valid until the commit writes it. An
/// output destroyed before its commit removes its temporary file, so nothing is left behind.
class StagedOutput {
 public:
  StagedOutput() = default;
  StagedOutput(StagedOutput&& other) noexcept;
  StagedOutput& operator=(StagedOutput&& other) noexcept;
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;
  ~StagedOutput();

  static Result<StagedOutput> stage(const std::string& path, const void* data, size_t size,
                                    const OutputOptions& options = {});
  /// Puts the staged data in place; a second call is an internal error.
  Status commit();
  /// Puts every output of `outputs` in place, or, when one fails, none of the files it would
  /// rename: first the outputs written directly ("-", devices, FIFOs, sockets; these cannot be
  /// taken back, so a failure among them comes before any file is touched), then the renames.
  /// Before a staged file is renamed over an existing destination, that destination is kept
  /// under a temporary name in its folder (a hard link); when a later rename fails, every
  /// destination already replaced is put back, every one that was new is removed, and the kept
  /// names go again, so every file is as it was and nothing is left behind. Where the folder's
  /// file system has no hard links, such an output is renamed last and cannot be taken back.
  /// On failure `*failed` (if given) is the index of the output the status is about. Every
  /// output is committed or discarded afterwards; one committed before is an internal error.
  static Status commitAll(std::vector<StagedOutput>& outputs, size_t* failed = nullptr);

 private:
  void discard();
  Status writeDirect() const;  ///< the commit of an output that is not staged (temp_ empty)
  std::string path_;  ///< as given; empty once committed or discarded
  std::string temp_;  ///< the temporary file, empty when the data goes straight to path_
  std::string real_;  ///< what temp_ is renamed to (a symbolic link's file)
  const void* data_ = nullptr;
  size_t size_ = 0;
  bool binary_ = true;
};

/// The file name without directories and without its last extension ("a/b/smile.obj" -> "smile").
std::string pathStem(const std::string& path);

/// The lower-cased last extension without the dot ("a/b.GLB" -> "glb"), or "".
std::string pathExtension(const std::string& path);

/// True when both paths name the same existing file (same device and inode).
bool sameFile(const std::string& a, const std::string& b);

}  // namespace morphpack
