#include "mocap/io/joint_stream.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>

#include <glog/logging.h>

namespace mocap {
namespace {

void AppendNumber(double value, int digits, std::string* out) {
  if (!std::isfinite(value)) {
    *out += "null";
    return;
  }
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, value);
  *out += buffer;
}

// A JSON string of a joint name (names are ours, but quote what JSON needs quoted).
void AppendString(const std::string& text, std::string* out) {
  *out += '"';
  for (char c : text) {
    if (c == '"' || c == '\\') *out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    *out += c;
  }
  *out += '"';
}

}  // namespace

JointStream::~JointStream() { Close(); }

Status JointStream::Open(const std::string& spec, std::vector<std::string> joint_names) {
  Close();
  spec_ = spec;
  joint_names_ = std::move(joint_names);
  if (spec == "stdout") {
    to_stdout_ = true;
    open_ = true;
    return Status::Ok();
  }
  const std::string usage = "--stream " + spec + ": expected stdout, udp:PORT or udp:HOST:PORT";
  if (spec.rfind("udp:", 0) != 0) return Status::Error(usage);
  std::string host = "127.0.0.1", port_text = spec.substr(4);
  const size_t colon = port_text.rfind(':');
  if (colon != std::string::npos) {
    host = port_text.substr(0, colon);
    port_text = port_text.substr(colon + 1);
  }
  char* end = nullptr;
  const long port = std::strtol(port_text.c_str(), &end, 10);
  if (port_text.empty() || *end != '\0' || port < 1 || port > 65535) {
    return Status::Error(usage + " (the port must be 1-65535)");
  }
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &address.sin_addr) != 1) {
    return Status::Error(usage + " (" + host + " is not an IPv4 address)");
  }
  socket_ = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (socket_ < 0) {
    return Status::IoError("--stream " + spec + ": cannot open a UDP socket (" +
                           std::strerror(errno) + ")");
  }
  peer_.resize(sizeof(address));
  std::memcpy(peer_.data(), &address, sizeof(address));
  open_ = true;
  return Status::Ok();
}

std::string JointStream::Format(int frame, double time_s, double latency_ms,
                                const std::vector<Eigen::Vector3d>& positions) const {
  CHECK_EQ(positions.size(), joint_names_.size());
  std::string out;
  out.reserve(64 + 48 * positions.size());
  out += "{\"frame\": " + std::to_string(frame) + ", \"time\": ";
  AppendNumber(time_s, 6, &out);
  out += ", \"latency_ms\": ";
  AppendNumber(latency_ms >= 0.0 ? latency_ms : NAN, 2, &out);
  out += ", \"joints\": {";
  for (size_t j = 0; j < positions.size(); ++j) {
    if (j > 0) out += ", ";
    AppendString(joint_names_[j], &out);
    out += ": [";
    for (int k = 0; k < 3; ++k) {
      if (k > 0) out += ", ";
      AppendNumber(positions[j][k], 5, &out);
    }
    out += ']';
  }
  out += "}}";
  return out;
}

Status JointStream::Send(int frame, double time_s, double latency_ms,
                         const std::vector<Eigen::Vector3d>& positions) {
  if (!open_) return Status::Error("the joint stream is not open");
  if (positions.size() != joint_names_.size()) {
    return Status::Error("--stream: " + std::to_string(positions.size()) + " joints for " +
                         std::to_string(joint_names_.size()) + " names");
  }
  std::string message = Format(frame, time_s, latency_ms, positions);
  if (to_stdout_) {
    message += '\n';
    std::cout << message << std::flush;  // a reader of a pipe wants each frame as it comes
    if (!std::cout) return Status::IoError("--stream stdout: cannot write to standard output");
    return Status::Ok();
  }
  // Fire and forget: with nobody listening the kernel may report ECONNREFUSED for an earlier
  // datagram; a live stream carries on regardless.
  (void)sendto(socket_, message.data(), message.size(), MSG_DONTWAIT,
               reinterpret_cast<const sockaddr*>(peer_.data()),
               static_cast<socklen_t>(peer_.size()));
  return Status::Ok();
}

void JointStream::Close() {
  if (socket_ >= 0) close(socket_);
  socket_ = -1;
  open_ = false;
  to_stdout_ = false;
}

}  // namespace mocap
