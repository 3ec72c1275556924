// The simulated controller's UDP link (tools/sim/egm_robot_link) against a sensor peer on
// loopback that decodes with the firmware's decoder and answers with the firmware's encoder:
// every EgmRobot answered, the newest reply kept, datagrams from a foreign endpoint ignored, and
// the oracle's line (tools/sim/oracle) in the base frame, close to the drag flight near the domes.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <thread>

#include "../repo_file.hpp"
#include "parry/egm_codec.hpp"
#include "sim/egm_robot_link.hpp"
#include "sim/oracle.hpp"

namespace {

using namespace parry;

// Answers each EgmRobot with planned = feedback + offset (deg), seqno = the robot's.
class EchoSensor {
public:
    explicit EchoSensor(double offset_deg) : offset_(offset_deg) {
        fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_port = 0;
        ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
        ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
        socklen_t n = sizeof a;
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n);
        port_ = ntohs(a.sin_port);
        thread_ = std::thread([this] { serve(); });
    }
    ~EchoSensor() {
        stop_ = true;
        thread_.join();
        ::close(fd_);
    }
    [[nodiscard]] int port() const { return port_; }
    std::atomic<int> answered{0};

private:
    void serve() {
        while (!stop_) {
            pollfd p{fd_, POLLIN, 0};
            if (::poll(&p, 1, 20) <= 0) continue;
            unsigned char in[2048];
            sockaddr_in from{};
            socklen_t n = sizeof from;
            const ssize_t got = ::recvfrom(fd_, in, sizeof in, 0, reinterpret_cast<sockaddr*>(&from), &n);
            EgmRobot robot;
            if (got <= 0 || decode_egm_robot(in, static_cast<std::size_t>(got), robot) != EgmDecodeStatus::kOk)
                continue;
            EgmSensor s;
            s.has_header = true;
            s.header = {true, robot.header.seqno, true, robot.header.tm, true, EgmMessageType::kCorrection};
            s.has_planned = true;
            s.planned.has_joints = true;
            s.planned.joints = robot.feedback.joints;
            for (std::size_t j = 0; j < s.planned.joints.count; ++j) s.planned.joints.values[j] += offset_;
            unsigned char out[512];
            std::size_t written = 0;
            if (encode_egm_sensor(s, out, sizeof out, written) != EgmEncodeStatus::kOk) continue;
            // Counted before the send: the peer may read the reply and check the count before
            // this thread runs again.
            ++answered;
            ::sendto(fd_, out, written, 0, reinterpret_cast<sockaddr*>(&from), n);
        }
    }
    double offset_;
    int fd_ = -1;
    int port_ = 0;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

EgmConfig loopback(int port) {
    EgmConfig c;
    c.port = port;
    return c;
}

TEST(SimEgmLink, EveryEgmRobotIsAnsweredAndTheReplyDecoded) {
    EchoSensor sensor(1.0);
    sim::EgmUdpPeer peer;
    std::string error;
    ASSERT_TRUE(peer.open(loopback(sensor.port()), error)) << error;
    EgmRobot robot;
    robot.has_header = true;
    robot.header = {true, 0, true, 0, true, EgmMessageType::kData};
    robot.has_feedback = true;
    robot.feedback.has_joints = true;
    for (int j = 0; j < 6; ++j) (void)robot.feedback.joints.push(10.0 * j);
    for (std::uint32_t i = 1; i <= 50; ++i) {
        robot.header.seqno = i;
        ASSERT_TRUE(peer.send(robot));
        EgmSensor reply;
        ASSERT_TRUE(peer.receive_newest(reply, 1.0)) << "no reply to " << i;
        EXPECT_EQ(reply.header.seqno, i);
        ASSERT_EQ(reply.planned.joints.count, 6u);
        EXPECT_DOUBLE_EQ(reply.planned.joints.values[3], 31.0);
    }
    EXPECT_EQ(sensor.answered.load(), 50);
}

TEST(SimEgmLink, KeepsTheNewestReplyAndIgnoresForeignSenders) {
    EchoSensor sensor(0.0);
    sim::EgmUdpPeer peer;
    std::string error;
    ASSERT_TRUE(peer.open(loopback(sensor.port()), error)) << error;
    EgmRobot robot;
    robot.has_header = true;
    robot.header = {true, 0, false, 0, true, EgmMessageType::kData};
    for (std::uint32_t i = 1; i <= 5; ++i) {
        robot.header.seqno = i;
        ASSERT_TRUE(peer.send(robot));
    }
    // A stranger aims a valid-looking EgmSensor at the robot's port.
    const int stranger = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(peer.local_port());
    ::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    EgmSensor fake;
    fake.has_header = true;
    fake.header = {true, 999, false, 0, true, EgmMessageType::kCorrection};
    unsigned char bytes[64];
    std::size_t written = 0;
    ASSERT_EQ(encode_egm_sensor(fake, bytes, sizeof bytes, written), EgmEncodeStatus::kOk);
    ::sendto(stranger, bytes, written, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
    ::close(stranger);
    while (sensor.answered.load() < 5) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EgmSensor reply;
    ASSERT_TRUE(peer.receive_newest(reply, 0.0));
    EXPECT_EQ(reply.header.seqno, 5u);
    EXPECT_EQ(peer.superseded(), 4u);
    EXPECT_EQ(peer.foreign(), 1u);
}

TEST(SimOracle, LineIsTheBaseFrameParabolaThatFitsTheFlightNearTheDomes) {
    CellSetup cell;
    std::string error;
    ASSERT_TRUE(load_cell_setup(parry::testing::repo_file("board/sim/cell.toml"), cell, error)) << error;
    // A yawed, offset base, so world and base frames differ.
    cell.config.robot.base_yaw = 0.3;
    cell.config.robot.base_xy = Eigen::Vector2d(0.2, -0.1);
    sim::Launcher launcher(cell.config, sim::protocol_distribution(sim::Protocol::kSim), 9);
    sim::OracleConfig oc;
    oc.age = 0.07;
    for (int i = 0; i < 50; ++i) {
        const sim::Throw t = launcher.next();
        const auto flight =
            sim::ball_flight(t.launch, sim::kFlightStep,
                             static_cast<int>(std::lround(t.flight_time / sim::kFlightStep)), launcher.drag());
        const sim::OraclePrediction p = sim::oracle_prediction(t, flight, cell.config, oc, i + 1);
        // Near the domes a parabola fits the drag flight to a few millimetres.
        EXPECT_LT(p.fit_rms, 0.01) << i;
        EXPECT_LT(p.fit_max, 0.03) << i;
        // The fitted parabola, evaluated at D_i entry, is where the ball really is then.
        const double tau = t.crossing.inner_time - p.observed_at;
        const Eigen::Vector3d at_inner = p.p_world + p.v_world * tau + Eigen::Vector3d(0, 0, -0.5 * 9.81 * tau * tau);
        EXPECT_LT((at_inner -
                   flight[static_cast<std::size_t>(std::lround(t.crossing.inner_time / sim::kFlightStep))].position)
                      .norm(),
                  0.03);
        // The line: age, then P and V in the base frame, then the ball's id.
        double v[7];
        int ball = 0;
        ASSERT_EQ(std::sscanf(p.line.c_str(), "path %lf %lf %lf %lf %lf %lf %lf ball %d", &v[0], &v[1], &v[2], &v[3],
                              &v[4], &v[5], &v[6], &ball),
                  8);
        EXPECT_EQ(ball, i + 1);
        EXPECT_DOUBLE_EQ(v[0], 0.07);
        const Eigen::Isometry3d T = cell.config.robot.T_world_base();
        EXPECT_LT((T * Eigen::Vector3d(v[1], v[2], v[3]) - p.p_world).norm(), 1e-6);
        EXPECT_LT((T.linear() * Eigen::Vector3d(v[4], v[5], v[6]) - p.v_world).norm(), 1e-6);
        EXPECT_DOUBLE_EQ(p.due_at, 0.07);
    }
}

}  // namespace
