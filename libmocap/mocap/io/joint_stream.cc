#include "mocap/io/joint_stream.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <iostream>

#include <glog/logging.h>
#include <nlohmann/json.hpp>

namespace mocap {
namespace {

// Rounded to `digits` decimals (10 um for positions: a short message); null when not finite.
nlohmann::ordered_json Rounded(double value, int digits) {
  if (!std::isfinite(value)) return nullptr;
  const double scale = std::pow(10.0, digits);
  return std::round(value * scale) / scale;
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
  nlohmann::ordered_json joints = nlohmann::ordered_json::object();
  for (size_t j = 0; j < positions.size(); ++j) {
    joints[joint_names_[j]] = {Rounded(positions[j].x(), 5), Rounded(positions[j].y(), 5),
                               Rounded(positions[j].z(), 5)};
  }
  const nlohmann::ordered_json message = {
      {"frame", frame},
      {"time", Rounded(time_s, 6)},
      {"latency_ms", latency_ms >= 0.0 ? Rounded(latency_ms, 2) : nullptr},
      {"joints", joints}};
  return message.dump();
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
