#pragma once

// Joints streamed as they are tracked (docs/live.md, "Streaming"): one JSON object per tracked
// frame, as a line on standard output or as one UDP datagram, so that a game engine, a plot or a
// script can follow a live run:
//
//   {"frame":12,"time":0.4,"latency_ms":41.2,"joints":{"head":[0.01,1.62,0.03],...}}
//
// Positions are world metres (DESIGN.md §3), in the joint order given to Open; "latency_ms" is
// capture to joints, or null when the frames are not live.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mocap/core/status.h"

namespace mocap {

class JointStream {
 public:
  JointStream() = default;
  JointStream(const JointStream&) = delete;
  JointStream& operator=(const JointStream&) = delete;
  ~JointStream();

  // `spec`: "stdout", or "udp:PORT" / "udp:HOST:PORT" (an IPv4 address, default 127.0.0.1).
  // Errors: an unknown form, a bad port or address.
  Status Open(const std::string& spec, std::vector<std::string> joint_names);
  bool is_open() const { return open_; }

  // One frame's message. A datagram nobody listens for is not an error (UDP has no receiver to
  // wait for); a failed write to standard output is.
  Status Send(int frame, double time_s, double latency_ms,
              const std::vector<Eigen::Vector3d>& positions);

  // The message Send writes (without the newline).
  std::string Format(int frame, double time_s, double latency_ms,
                     const std::vector<Eigen::Vector3d>& positions) const;

  void Close();

 private:
  bool open_ = false;
  bool to_stdout_ = false;
  int socket_ = -1;
  std::string spec_;
  std::vector<std::string> joint_names_;
  // The peer's sockaddr_in, kept as bytes so that this header needs no socket headers.
  std::vector<uint8_t> peer_;
};

}  // namespace mocap
