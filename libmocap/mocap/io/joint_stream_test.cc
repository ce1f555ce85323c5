#include "mocap/io/joint_stream.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace mocap {
namespace {

const std::vector<std::string> kNames = {"head", "pelvis"};
const std::vector<Eigen::Vector3d> kJoints = {{0.01, 1.62, -0.03}, {0.0, 0.95, 0.125}};

TEST(JointStream, MessageIsOneJsonObjectWithEveryJoint) {
  JointStream stream;
  ASSERT_TRUE(stream.Open("stdout", kNames).ok());
  const nlohmann::json json = nlohmann::json::parse(stream.Format(12, 0.4, 41.25, kJoints));
  EXPECT_EQ(json["frame"], 12);
  EXPECT_DOUBLE_EQ(json["time"].get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(json["latency_ms"].get<double>(), 41.25);
  ASSERT_EQ(json["joints"].size(), 2u);
  EXPECT_DOUBLE_EQ(json["joints"]["head"][1].get<double>(), 1.62);
  EXPECT_DOUBLE_EQ(json["joints"]["pelvis"][2].get<double>(), 0.125);
  // Not live: no latency.
  EXPECT_TRUE(nlohmann::json::parse(stream.Format(1, 0.0, -1.0, kJoints))["latency_ms"].is_null());
  EXPECT_FALSE(stream.Send(1, 0.0, 1.0, {kJoints[0]}).ok());  // one position for two names
}

TEST(JointStream, UdpDatagramReachesAListenerOnLocalhost) {
  const int listener = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;  // any free port
  ASSERT_EQ(bind(listener, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  socklen_t length = sizeof(address);
  ASSERT_EQ(getsockname(listener, reinterpret_cast<sockaddr*>(&address), &length), 0);
  const int port = ntohs(address.sin_port);

  JointStream stream;
  const Status opened = stream.Open("udp:127.0.0.1:" + std::to_string(port), kNames);
  ASSERT_TRUE(opened.ok()) << opened.message();
  ASSERT_TRUE(stream.Send(7, 0.25, 30.0, kJoints).ok());
  pollfd wait{listener, POLLIN, 0};
  ASSERT_EQ(poll(&wait, 1, 5000), 1) << "no datagram within 5 s";
  char buffer[4096];
  const ssize_t received = recv(listener, buffer, sizeof(buffer), 0);
  ASSERT_GT(received, 0);
  const nlohmann::json json = nlohmann::json::parse(std::string(buffer, received));
  EXPECT_EQ(json["frame"], 7);
  EXPECT_DOUBLE_EQ(json["joints"]["head"][0].get<double>(), 0.01);
  close(listener);
}

TEST(JointStream, RefusesUnknownForms) {
  JointStream stream;
  for (const char* bad : {"tcp:9000", "udp:", "udp:0", "udp:70000", "udp:x", "udp:localhost:9000",
                          "udp:1.2.3:9000", ""}) {
    const Status status = stream.Open(bad, kNames);
    EXPECT_FALSE(status.ok()) << bad;
    EXPECT_NE(status.message().find("--stream"), std::string::npos) << status.message();
  }
  EXPECT_TRUE(stream.Open("udp:9000", kNames).ok());  // nobody listening is fine
  EXPECT_TRUE(stream.Send(0, 0.0, 1.0, kJoints).ok());
}

}  // namespace
}  // namespace mocap
