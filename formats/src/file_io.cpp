#include "morphpack/formats/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cstdlib>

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
      if (want > out.capacity()) {
        if (used == 0) std::vector<uint8_t>().swap(out);  // nothing to keep: no copy
        out.reserve(want + want / 8);  // room for a somewhat larger next file in a reused buffer
      }
      out.resize(want);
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

Status writeOutput(const std::string& path, const void* data, size_t size,
                   const OutputOptions& options) {
  if (path == "-") {
    if (options.binary && isatty(STDOUT_FILENO))
      return usageError("refusing to write binary output to a terminal");
    MORPHPACK_RETURN_IF_ERROR(writeAll(STDOUT_FILENO, data, size));
    return Status::ok();
  }
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) return ioError("is a directory");
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    // A device, FIFO or socket (/dev/null, /dev/full, a pipe) cannot be replaced atomically and
    // must never be replaced by a regular file (as root, rename() would do exactly that): write
    // into it directly.
    int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) return ioError(lowerFirst(osReason(errno)));
    if (options.binary && isatty(fd)) {
      ::close(fd);
      return usageError("refusing to write binary output to a terminal");
    }
    Status s = writeAll(fd, data, size);
    if (::close(fd) != 0 && s) s = ioError(lowerFirst(osReason(errno)));
    return s;
  }
  // An output that is a symbolic link to an existing file: replace the file it points to (in
  // its own folder, so that the rename stays atomic), not the link.
  std::string real = path;
  if (::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    if (char* resolved = ::realpath(path.c_str(), nullptr)) {
      real = resolved;
      std::free(resolved);
    }
  }
  std::string dir = ".";
  std::string base = real;
  size_t slash = real.find_last_of('/');
  if (slash != std::string::npos) {
    dir = slash == 0 ? "/" : real.substr(0, slash);
    base = real.substr(slash + 1);
  }
  std::string tmpl = dir + "/." + base + ".tmp.XXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  int fd = mkstemp(name.data());
  if (fd < 0) return ioError(lowerFirst(osReason(errno)));
  // Keep the permissions an existing output had; new files get 0666 & ~umask like fopen.
  mode_t mode;
  if (::stat(real.c_str(), &st) == 0) {
    mode = st.st_mode & 07777;
  } else {
    mode_t mask = umask(0);
    umask(mask);
    mode = 0666 & ~mask;
  }
  fchmod(fd, mode);
  Status s = writeAll(fd, data, size);
  if (s && fsync(fd) != 0 && errno != EINVAL && errno != EROFS)
    s = ioError(lowerFirst(osReason(errno)));
  if (::close(fd) != 0 && s) s = ioError(lowerFirst(osReason(errno)));
  if (s && ::rename(name.data(), real.c_str()) != 0) s = ioError(lowerFirst(osReason(errno)));
  if (!s) ::unlink(name.data());
  return s;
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
