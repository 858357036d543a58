#include "tool.h"

#include <unistd.h>

#include <clocale>

#include "morphpack/formats/file_io.h"

#ifndef MORPHPACK_VERSION
#define MORPHPACK_VERSION "0.0.0"
#endif

namespace morphpack {

namespace {
std::string lowerFirst(std::string s) {
  if (!s.empty() && s[0] >= 'A' && s[0] <= 'Z') s[0] = static_cast<char>(s[0] - 'A' + 'a');
  while (!s.empty() && (s.back() == '.' || s.back() == '\n')) s.pop_back();
  return s;
}
}  // namespace

Tool::Tool(const char* name, const char* description) : name_(name), app_(description, name) {
  std::setlocale(LC_ALL, "C");
  app_.set_help_flag("-h,--help", "Print this help and exit");
  app_.add_flag("-q,--quiet", quiet_, "Print nothing but errors");
  app_.add_flag("-v,--verbose", verbose_, "Explain each decision on stderr");
  app_.set_version_flag("--version",
                        std::string(name) + " (morphpack) " + MORPHPACK_VERSION + ", target file format " +
                            std::to_string(kFormatVersionMajor) + "." + std::to_string(kFormatVersionMinor),
                        "Print the tool and format versions and exit");
  progress_enabled_ = isatty(STDERR_FILENO) != 0;
}

int Tool::parse(int argc, char** argv) {
  try {
    app_.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app_.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: error: %s\n", name_.c_str(), lowerFirst(e.what()).c_str());
    std::fprintf(stderr, "Run '%s --help' for usage.\n", name_.c_str());
    return static_cast<int>(ErrorCode::kUsage);
  }
  if (quiet_) progress_enabled_ = false;
  return -1;
}

int Tool::fail(const std::string& path, const Status& status) const {
  if (path.empty())
    std::fprintf(stderr, "%s: error: %s\n", name_.c_str(), status.message().c_str());
  else
    std::fprintf(stderr, "%s: error: '%s': %s\n", name_.c_str(), path.c_str(),
                 status.message().c_str());
  return static_cast<int>(status.code());
}

int Tool::usage(const std::string& message) const {
  std::fprintf(stderr, "%s: error: %s\n", name_.c_str(), message.c_str());
  return static_cast<int>(ErrorCode::kUsage);
}

void Tool::warn(const std::string& message) const {
  if (!quiet_) std::fprintf(stderr, "%s: warning: %s\n", name_.c_str(), message.c_str());
}

void Tool::note(const std::string& message) const {
  if (verbose()) std::fprintf(stderr, "%s: %s\n", name_.c_str(), message.c_str());
}

Result<TargetSet> Tool::readTargets(const std::string& path, TargetFileInfo* info) const {
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, readInput(path));
  return readTargetFile(bytes.data(), bytes.size(), info);
}

Status Tool::writeTargets(const std::string& path, const TargetSet& set,
                          const WriteOptions& options) const {
  MORPHPACK_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, writeTargetFile(set, options));
  return writeOutput(path, bytes.data(), bytes.size());
}

void Tool::progress(const char* what, size_t done, size_t total) const {
  if (!progress_enabled_) return;
  std::fprintf(stderr, "\r%s: %s %zu/%zu", name_.c_str(), what, done, total);
  if (done == total) std::fputc('\n', stderr);
  std::fflush(stderr);
}

std::string formatFloat(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace morphpack
