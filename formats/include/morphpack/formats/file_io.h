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
/// folder, commit() renames it over the destination. "-" and a destination that is a device,
/// FIFO or socket cannot be staged: stage() only checks them and keeps `data`, which must then
/// stay valid until commit() writes it. An output destroyed before commit() removes its
/// temporary file, so nothing is left behind.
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

 private:
  void discard();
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
