#pragma once

#include <string>
#include <utility>

namespace mocap {

// The result of anything a user can get wrong (a missing file, bad YAML, wrong sizes, NaN).
// Programming errors are CHECKs instead. The message names the file and the problem, in one line,
// so that the command-line tools can print it as it is and exit with code 1.
class Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message)); }

  bool ok() const { return ok_; }
  const std::string& message() const { return message_; }

  // Prefixes the message with context, e.g. the file name: "rig.yaml: " + message.
  Status WithContext(const std::string& context) const {
    return ok_ ? *this : Status(context + ": " + message_);
  }

 private:
  explicit Status(std::string message) : ok_(false), message_(std::move(message)) {}

  bool ok_ = true;
  std::string message_;
};

}  // namespace mocap

#define MOCAP_RETURN_IF_ERROR(expr)             \
  do {                                          \
    ::mocap::Status mocap_status_ = (expr);     \
    if (!mocap_status_.ok()) return mocap_status_; \
  } while (0)
