#include "morphpack/formats/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>

namespace morphpack {

namespace {
std::string osReason(int err) { return std::strerror(err); }

std::string lowerFirst(std::string s) {
  if (!s.empty() && s[0] >= 'A' && s[0] <= 'Z') s[0] = static_cast<char>(s[0] - 'A' + 'a');
  return s;
}

// Reads to the end of `fd` straight into `out`, replacing its contents. Its old bytes are
// overwritten, not cleared first, so a reused buffer is not zero-filled again.
Status readAll(int fd, std::vector<uint8_t>& out) {
  size_t chunk = size_t(1) << 16;
  struct stat st;
  if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0)
    chunk = static_cast<size_t>(st.st_size) + 1;  // one read, and one more to see the end
  size_t used = 0;
  for (;;) {
    if (out.size() <= used) {  // grow only when full
      const size_t want = used + chunk;
      try {
        if (want > out.capacity()) {
          if (used == 0) std::vector<uint8_t>().swap(out);  // nothing to keep: no copy
          out.reserve(want + want / 8);  // room for a somewhat larger next file in a reused buffer
        }
        out.resize(want);
      } catch (const std::bad_alloc&) {  // an endless stream (/dev/zero), or a file beyond memory
        std::vector<uint8_t>().swap(out);
        return ioError("does not fit in memory (" + std::to_string(used) + " bytes read)");
      } catch (const std::length_error&) {
        std::vector<uint8_t>().swap(out);
        return ioError("does not fit in memory (" + std::to_string(used) + " bytes read)");
      }
    }
    ssize_t n = ::read(fd, out.data() + used, out.size() - used);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      out.clear();
      return ioError(lowerFirst(osReason(errno)));
    }
    used += static_cast<size_t>(n);
    chunk = std::max(chunk, used);  // grow geometrically when the size was not known
  }
  out.resize(used);
  return Status::ok();
}

// A mkstemp template for a temporary file beside `real`, in its folder: ".NAME.<tag>.XXXXXX"
// (`tag` has 3 letters). A name near the 255-byte limit of a file name, or a path near the
// 4095-byte limit of a path, keeps only the start of NAME, or none of it (".XXXXXX"), so that
// any output path of up to 4095 bytes whose folder's path is at most 4087 bytes can be written.
std::vector<char> siblingTemplate(const std::string& real, const char* tag) {
  std::string dir = ".";
  std::string base = real;
  size_t slash = real.find_last_of('/');
  if (slash != std::string::npos) {
    dir = slash == 0 ? "/" : real.substr(0, slash);
    base = real.substr(slash + 1);
  }
  constexpr size_t kNameMax = 255, kPathMax = 4095, kAround = 12;  // "." and ".tmp.XXXXXX"
  if (base.size() > kNameMax - kAround) base.resize(kNameMax - kAround);
  const size_t fixed = dir.size() + 1 + kAround;  // "DIR/" + "." + ".tmp.XXXXXX"
  if (fixed + base.size() > kPathMax && fixed < kPathMax) base.resize(kPathMax - fixed);
  std::string tmpl = fixed < kPathMax ? dir + "/." + base + "." + tag + ".XXXXXX" : dir + "/.XXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  return name;
}

// What a group commit can do to take back the rename of one output (commitAll).
enum class Undo {
  kNone,    // nothing to take back: renamed last, or not renamed at all
  kRemove,  // the destination was new: remove it
  kPutBack,  // the old destination is kept under `kept`: rename it back
  kCannot,  // the old destination could not be kept (no hard links there)
};

// Keeps the file (or symbolic link) now at `real` under a new name in its folder, as a hard link
// (no copy): `*kept` is that name and `*undo` kPutBack. A destination that does not exist gives
// kRemove. Where link() is not supported (a file system without hard links, or one that refuses
// this file: too many links, or, as for an immutable file, not permitted) `*undo` is kCannot and
// the caller falls back to a plain rename, as a single commit does. Other errors fail.
Status keepOld(const std::string& real, std::string* kept, Undo* undo) {
  struct stat st;
  if (::lstat(real.c_str(), &st) != 0) {
    // Not there: the rename creates it. Any other reason (not searchable, ...) is the rename's to
    // report; then there is nothing known to undo.
    *undo = errno == ENOENT ? Undo::kRemove : Undo::kCannot;
    return Status::ok();
  }
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::vector<char> name = siblingTemplate(real, "old");
    int fd = mkstemp(name.data());  // a fresh name; link() needs it free, so it goes again
    if (fd < 0) return ioError(lowerFirst(osReason(errno)));
    ::close(fd);
    ::unlink(name.data());
    if (::link(real.c_str(), name.data()) == 0) {
      *kept = name.data();
      *undo = Undo::kPutBack;
      return Status::ok();
    }
    if (errno == EEXIST) continue;  // taken in between by another process: another name
    if (errno == EPERM || errno == ENOTSUP || errno == EOPNOTSUPP || errno == EMLINK || errno == ENOSYS) {
      *undo = Undo::kCannot;
      return Status::ok();
    }
    return ioError(lowerFirst(osReason(errno)));
  }
  return ioError("no free temporary name");
}

Status writeAll(int fd, const void* data, size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  while (size > 0) {
    ssize_t n = ::write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return ioError(lowerFirst(osReason(errno)));
    }
    p += n;
    size -= static_cast<size_t>(n);
  }
  return Status::ok();
}
}  // namespace

Result<std::vector<uint8_t>> readInput(const std::string& path) {
  std::vector<uint8_t> out;
  MORPHPACK_RETURN_IF_ERROR(readInputInto(path, out));
  return out;
}

Status readInputInto(const std::string& path, std::vector<uint8_t>& out) {
  if (path == "-") return readAll(STDIN_FILENO, out);
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return ioError(lowerFirst(osReason(errno)));
  struct stat st;
  if (fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd);
    return ioError("is a directory");
  }
  Status s = readAll(fd, out);
  ::close(fd);
  return s;
}

StagedOutput::StagedOutput(StagedOutput&& o) noexcept { *this = std::move(o); }

StagedOutput& StagedOutput::operator=(StagedOutput&& o) noexcept {
  if (this != &o) {
    discard();
    path_ = std::move(o.path_);
    temp_ = std::move(o.temp_);
    real_ = std::move(o.real_);
    data_ = o.data_;
    size_ = o.size_;
    binary_ = o.binary_;
    o.path_.clear();
    o.temp_.clear();
    o.data_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

StagedOutput::~StagedOutput() { discard(); }

void StagedOutput::discard() {
  if (!temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
  path_.clear();
}

Result<StagedOutput> StagedOutput::stage(const std::string& path, const void* data, size_t size,
                                         const OutputOptions& options) {
  StagedOutput out;
  out.path_ = path;
  out.binary_ = options.binary;
  struct stat st;
  if (path == "-" || (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))) {
    if (path != "-" && S_ISDIR(st.st_mode)) return ioError("is a directory");
    if (path == "-" && options.binary && isatty(STDOUT_FILENO))
      return usageError("refusing to write binary output to a terminal");
    // stdout, or a device, FIFO or socket (/dev/null, /dev/full, a pipe): it cannot be replaced
    // atomically and must never be replaced by a regular file (as root, rename() would do
    // exactly that), so commit() writes into it directly.
    out.data_ = data;
    out.size_ = size;
    return out;
  }
  // An output that is a symbolic link to an existing file: replace the file it points to (in
  // its own folder, so that the rename stays atomic), not the link.
  out.real_ = path;
  if (::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    if (char* resolved = ::realpath(path.c_str(), nullptr)) {
      out.real_ = resolved;
      std::free(resolved);
    }
  }
  std::vector<char> name = siblingTemplate(out.real_, "tmp");
  int fd = mkstemp(name.data());
  if (fd < 0) return ioError(lowerFirst(osReason(errno)));
  out.temp_ = name.data();  // from here on, failing removes it
  // Keep the permissions an existing output had; new files get 0666 & ~umask like fopen.
  mode_t mode;
  if (::stat(out.real_.c_str(), &st) == 0) {
    mode = st.st_mode & 07777;
  } else {
    mode_t mask = umask(0);
    umask(mask);
    mode = 0666 & ~mask;
  }
  fchmod(fd, mode);
  Status s = writeAll(fd, data, size);
  if (s && fsync(fd) != 0 && errno != EINVAL && errno != EROFS) s = ioError(lowerFirst(osReason(errno)));
  if (::close(fd) != 0 && s) s = ioError(lowerFirst(osReason(errno)));
  if (!s) return s;
  return out;
}

Status StagedOutput::writeDirect() const {
  if (path_ == "-") return writeAll(STDOUT_FILENO, data_, size_);
  int fd = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return ioError(lowerFirst(osReason(errno)));
  if (binary_ && isatty(fd)) {
    ::close(fd);
    return usageError("refusing to write binary output to a terminal");
  }
  Status s = writeAll(fd, data_, size_);
  if (::close(fd) != 0 && s) s = ioError(lowerFirst(osReason(errno)));
  return s;
}

Status StagedOutput::commit() {
  if (path_.empty()) return internalError("output: commit() of nothing staged");
  Status s = Status::ok();
  if (!temp_.empty()) {
    if (::rename(temp_.c_str(), real_.c_str()) != 0) s = ioError(lowerFirst(osReason(errno)));
    else temp_.clear();
  } else {
    s = writeDirect();
  }
  discard();
  return s;
}

Status StagedOutput::commitAll(std::vector<StagedOutput>& outputs, size_t* failed) {
  struct Step {
    size_t index;
    Undo undo = Undo::kNone;
    std::string kept;  // with kPutBack: the old destination's other name
  };
  std::vector<Step> steps;  // the renames, in the order they are done
  auto removeKept = [&steps] {
    for (const Step& st : steps)
      if (st.undo == Undo::kPutBack) ::unlink(st.kept.c_str());
  };
  auto fail = [&](size_t i, Status s) {
    if (failed) *failed = i;
    for (StagedOutput& o : outputs) o.discard();  // removes the temporary files not renamed
    return s;
  };
  for (size_t i = 0; i < outputs.size(); ++i)
    if (outputs[i].path_.empty()) return fail(i, internalError("output: commit() of nothing staged"));
  // (a) What cannot be staged is written first: when it fails, no file has been replaced yet.
  for (size_t i = 0; i < outputs.size(); ++i)
    if (outputs[i].temp_.empty()) {
      if (Status s = outputs[i].writeDirect(); !s) return fail(i, s);
    } else {
      steps.push_back({i, Undo::kNone, {}});
    }
  // (b) Keep every destination a rename may have to take back. The last rename never has to be
  // taken back (nothing fails after it), so it needs no kept copy; one that cannot be taken
  // back goes last instead, and then the one it displaces needs its copy.
  for (size_t k = 0; k + 1 < steps.size(); ++k)
    if (Status s = keepOld(outputs[steps[k].index].real_, &steps[k].kept, &steps[k].undo); !s) {
      removeKept();
      return fail(steps[k].index, s);
    }
  auto cannot = [](const Step& st) { return st.undo == Undo::kCannot; };
  if (!steps.empty() && std::any_of(steps.begin(), steps.end() - 1, cannot)) {
    Step& last = steps.back();
    if (Status s = keepOld(outputs[last.index].real_, &last.kept, &last.undo); !s) {
      removeKept();
      return fail(last.index, s);
    }
    std::stable_partition(steps.begin(), steps.end(), [&](const Step& st) { return !cannot(st); });
  }
  // (c) The renames; when one fails, the ones done before it are taken back, latest first.
  for (size_t k = 0; k < steps.size(); ++k) {
    StagedOutput& o = outputs[steps[k].index];
    if (::rename(o.temp_.c_str(), o.real_.c_str()) == 0) {
      o.temp_.clear();
      continue;
    }
    Status s = ioError(lowerFirst(osReason(errno)));
    for (size_t j = k; j-- > 0;) {
      Step& st = steps[j];
      const std::string& real = outputs[st.index].real_;
      if (st.undo == Undo::kRemove) {
        ::unlink(real.c_str());
      } else if (st.undo == Undo::kPutBack && ::rename(st.kept.c_str(), real.c_str()) != 0) {
        st.undo = Undo::kNone;  // could not be put back: the old file stays under its kept name
      } else if (st.undo == Undo::kPutBack) {
        st.undo = Undo::kNone;  // renamed back: nothing left to remove
      }
    }
    removeKept();
    return fail(steps[k].index, s);
  }
  removeKept();
  for (StagedOutput& o : outputs) o.discard();
  return Status::ok();
}

Status writeOutput(const std::string& path, const void* data, size_t size,
                   const OutputOptions& options) {
  MORPHPACK_ASSIGN_OR_RETURN(StagedOutput out, StagedOutput::stage(path, data, size, options));
  return out.commit();
}

std::string pathStem(const std::string& path) {
  size_t slash = path.find_last_of('/');
  std::string file = slash == std::string::npos ? path : path.substr(slash + 1);
  size_t dot = file.find_last_of('.');
  if (dot != std::string::npos && dot > 0) file = file.substr(0, dot);
  return file;
}

std::string pathExtension(const std::string& path) {
  size_t slash = path.find_last_of('/');
  size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return ext;
}

bool sameFile(const std::string& a, const std::string& b) {
  if (a == "-" || b == "-") return false;
  struct stat sa, sb;
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

}  // namespace morphpack
