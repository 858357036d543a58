// morphpack: status codes and Result<T>, shared by the library, the formats and the tools.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace morphpack {

/// Error classes. The numeric values are the documented process exit codes of every tool.
enum class ErrorCode : int {
  kOk = 0,            ///< success
  kUsage = 1,         ///< bad command line (unknown flag, value out of range)
  kIo = 2,            ///< a file could not be opened, read or written
  kInvalidInput = 3,  ///< input exists but is malformed, corrupted or inconsistent
  kInternal = 4,      ///< a bug in morphpack
  kUnsupported = 5,   ///< valid input that uses a feature morphpack does not support
  kCheckFailed = 6,   ///< a requested check (e.g. morph-stats --max-error) failed
};

/// A code and a message. The message is lowercase, has no full stop and does not name the
/// file; the tool prefixes `<tool>: error: '<path>': `.
class Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status ok() { return Status(); }

  bool isOk() const { return code_ == ErrorCode::kOk; }
  explicit operator bool() const { return isOk(); }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

inline Status invalidInput(std::string m) { return Status(ErrorCode::kInvalidInput, std::move(m)); }
inline Status unsupported(std::string m) { return Status(ErrorCode::kUnsupported, std::move(m)); }
inline Status ioError(std::string m) { return Status(ErrorCode::kIo, std::move(m)); }
inline Status usageError(std::string m) { return Status(ErrorCode::kUsage, std::move(m)); }
inline Status internalError(std::string m) { return Status(ErrorCode::kInternal, std::move(m)); }

/// Either a value or a non-ok Status.
template <typename T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}           // NOLINT(google-explicit-constructor)
  Result(Status status) : v_(std::move(status)) {     // NOLINT(google-explicit-constructor)
    assert(!std::get<Status>(v_).isOk());
  }

  bool isOk() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return isOk(); }
  const Status& status() const {
    static const Status kOkStatus;
    return isOk() ? kOkStatus : std::get<Status>(v_);
  }
  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace morphpack

/// Returns the status from the enclosing function when `expr` (a Status) is not ok.
#define MORPHPACK_RETURN_IF_ERROR(expr)          \
  do {                                           \
    ::morphpack::Status mp_status_ = (expr);     \
    if (!mp_status_.isOk()) return mp_status_;   \
  } while (0)

#define MORPHPACK_CONCAT_INNER(a, b) a##b
#define MORPHPACK_CONCAT(a, b) MORPHPACK_CONCAT_INNER(a, b)

/// `MORPHPACK_ASSIGN_OR_RETURN(auto x, f());` assigns the value or returns the status.
#define MORPHPACK_ASSIGN_OR_RETURN(lhs, expr) \
  MORPHPACK_ASSIGN_OR_RETURN_IMPL(MORPHPACK_CONCAT(mp_result_, __LINE__), lhs, expr)
#define MORPHPACK_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                                    \
  if (!tmp.isOk()) return tmp.status();                 \
  lhs = std::move(tmp).value()
