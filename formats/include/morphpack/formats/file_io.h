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

/// The file name without directories and without its last extension ("a/b/smile.obj" -> "smile").
std::string pathStem(const std::string& path);

/// The lower-cased last extension without the dot ("a/b.GLB" -> "glb"), or "".
std::string pathExtension(const std::string& path);

/// True when both paths name the same existing file (same device and inode).
bool sameFile(const std::string& a, const std::string& b);

}  // namespace morphpack
