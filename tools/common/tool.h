// morphpack: what every tool shares: CLI set-up, error reporting, target file I/O, progress.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "morphpack/formats/target_file.h"
#include "morphpack/status.h"
#include "morphpack/target_set.h"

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

  /// Parses argv. Returns -1 to go on, or the exit code to return at once (0 after --help or
  /// --version, 1 for a usage error, printed as `<tool>: error: <message>`).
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

  /// Reads and validates a target file ("-" = stdin).
  Result<TargetSet> readTargets(const std::string& path, TargetFileInfo* info = nullptr) const;
  /// Writes a target file atomically ("-" = stdout, never to a terminal).
  Status writeTargets(const std::string& path, const TargetSet& set,
                      const WriteOptions& options = {}) const;

  /// Progress on stderr ("name: what 3/57") only when stderr is a terminal and not --quiet.
  void progress(const char* what, size_t done, size_t total) const;

 private:
  std::string name_;
  CLI::App app_;
  bool quiet_ = false;
  bool verbose_ = false;
  bool progress_enabled_ = false;
};

/// Formats a number as printf("%.9g") in the C locale (round-trips float32 exactly).
std::string formatFloat(double v);

}  // namespace morphpack
