#pragma once

#include <string>
#include <utility>

namespace mocap {

// What went wrong, for callers that react differently (a driver skips a frame in which nobody is
// found, but stops on an unreadable file). The message is what a user reads; the code is for code.
enum class StatusCode {
  kOk,
  kInvalidInput,  // a file, option or argument that is malformed, inconsistent or out of range
  kNotFound,      // what was looked for is not there: nobody in view, no frame, no such file
  kIoError,       // reading or writing failed (permissions, a full disk, a device that stopped)
  kCancelled,     // a caller's callback asked to stop
};
const char* StatusCodeName(StatusCode code);  // "ok", "invalid input", "not found", ...

// The result of anything a user can get wrong (a missing file, bad YAML, wrong sizes, NaN).
// Programming errors are CHECKs instead. The message names the file and the problem, in one line,
// so that the command-line tools can print it as it is and exit with code 1.
class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) {
    return Status(StatusCode::kInvalidInput, std::move(message));
  }
  static Status NotFound(std::string message) {
    return Status(StatusCode::kNotFound, std::move(message));
  }
  static Status IoError(std::string message) {
    return Status(StatusCode::kIoError, std::move(message));
  }
  static Status Cancelled(std::string message) {
    return Status(StatusCode::kCancelled, std::move(message));
  }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // Prefixes the message with context, e.g. the file name: "rig.yaml: " + message. Keeps the code.
  Status WithContext(const std::string& context) const {
    return ok() ? *this : Status(code_, context + ": " + message_);
  }

 private:
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidInput:
      return "invalid input";
    case StatusCode::kNotFound:
      return "not found";
    case StatusCode::kIoError:
      return "i/o error";
    case StatusCode::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

}  // namespace mocap

#define MOCAP_RETURN_IF_ERROR(expr)                \
  do {                                             \
    ::mocap::Status mocap_status_ = (expr);        \
    if (!mocap_status_.ok()) return mocap_status_; \
  } while (0)
