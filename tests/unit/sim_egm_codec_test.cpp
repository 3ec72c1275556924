// The simulated controller's EGM codec (tools/sim/egm_robot_codec) against the firmware's
// opposite halves: EgmRobot encoded by the sim and decoded by parryd's decoder, EgmSensor encoded
// by parryd's encoder and decoded by the sim, over seeded random messages; and the sim's EgmRobot
// bytes equal to the test robot peer's hand-written encoding for the fields both emit.
#include <gtest/gtest.h>

#include <random>

#include "../support/egm_test_robot.hpp"
#include "sim/egm_robot_codec.hpp"

namespace {

using namespace parry;

EgmValues random_values(std::mt19937_64& gen, std::size_t count) {
    EgmValues v;
    std::uniform_real_distribution<double> u(-400.0, 400.0);
    for (std::size_t i = 0; i < count; ++i) (void)v.push(u(gen));
    return v;
}

void expect_same(const EgmValues& a, const EgmValues& b) {
    ASSERT_EQ(a.count, b.count);
    for (std::size_t i = 0; i < a.count; ++i) EXPECT_EQ(a.values[i], b.values[i]);
}

TEST(SimEgmCodec, RobotMessagesRoundTripThroughTheFirmwareDecoder) {
    std::mt19937_64 gen(1);
    for (int trial = 0; trial < 500; ++trial) {
        EgmRobot r;
        r.has_header = true;
        r.header.has_seqno = true;
        r.header.seqno = static_cast<std::uint32_t>(gen());
        r.header.has_tm = gen() % 2 == 0;
        r.header.tm = static_cast<std::uint32_t>(gen());
        r.header.has_mtype = true;
        r.header.mtype = EgmMessageType::kData;
        r.has_feedback = true;
        r.feedback.has_joints = true;
        r.feedback.joints = random_values(gen, gen() % 7);
        r.feedback.has_time = true;
        r.feedback.time = {gen() % 100000, gen() % 1000000};
        r.has_planned = gen() % 2 == 0;
        r.planned.has_joints = true;
        r.planned.joints = random_values(gen, 6);
        r.planned.has_external_joints = gen() % 2 == 0;
        r.planned.external_joints = random_values(gen, gen() % 3);
        r.has_motor_state = true;
        r.motor_state = gen() % 2 ? EgmMotorState::kOn : EgmMotorState::kOff;
        r.has_mci_state = true;
        r.mci_state = EgmMciState::kRunning;
        r.has_mci_convergence_met = gen() % 2 == 0;
        r.mci_convergence_met = gen() % 2 == 0;
        r.has_rapid_exec_state = true;
        r.rapid_exec_state = EgmRapidExecState::kRunning;
        r.has_utilization_rate = gen() % 2 == 0;
        r.utilization_rate = std::uniform_real_distribution<double>(0.0, 150.0)(gen);

        const std::vector<unsigned char> bytes = sim::encode_egm_robot(r);
        EgmRobot d;
        ASSERT_EQ(decode_egm_robot(bytes.data(), bytes.size(), d), EgmDecodeStatus::kOk);
        EXPECT_EQ(d.header.seqno, r.header.seqno);
        EXPECT_EQ(d.header.has_tm, r.header.has_tm);
        if (r.header.has_tm) {
            EXPECT_EQ(d.header.tm, r.header.tm);
        }
        EXPECT_EQ(d.header.mtype, EgmMessageType::kData);
        expect_same(d.feedback.joints, r.feedback.joints);
        EXPECT_EQ(d.feedback.time.sec, r.feedback.time.sec);
        EXPECT_EQ(d.feedback.time.usec, r.feedback.time.usec);
        EXPECT_EQ(d.has_planned, r.has_planned);
        if (r.has_planned) {
            expect_same(d.planned.joints, r.planned.joints);
            EXPECT_EQ(d.planned.has_external_joints, r.planned.has_external_joints);
            if (r.planned.has_external_joints) expect_same(d.planned.external_joints, r.planned.external_joints);
        }
        EXPECT_EQ(d.motor_state, r.motor_state);
        EXPECT_EQ(d.mci_state, r.mci_state);
        EXPECT_EQ(d.rapid_exec_state, r.rapid_exec_state);
        EXPECT_EQ(d.has_mci_convergence_met, r.has_mci_convergence_met);
        if (r.has_mci_convergence_met) {
            EXPECT_EQ(d.mci_convergence_met, r.mci_convergence_met);
        }
        EXPECT_EQ(d.has_utilization_rate, r.has_utilization_rate);
        if (r.has_utilization_rate) {
            EXPECT_EQ(d.utilization_rate, r.utilization_rate);
        }
    }
}

TEST(SimEgmCodec, SensorMessagesRoundTripFromTheFirmwareEncoder) {
    std::mt19937_64 gen(2);
    for (int trial = 0; trial < 500; ++trial) {
        EgmSensor s;
        s.has_header = true;
        s.header.has_seqno = true;
        s.header.seqno = static_cast<std::uint32_t>(gen());
        s.header.has_tm = true;
        s.header.tm = static_cast<std::uint32_t>(gen());
        s.header.has_mtype = true;
        s.header.mtype = EgmMessageType::kCorrection;
        s.has_planned = true;
        s.planned.has_joints = true;
        s.planned.joints = random_values(gen, 6);
        s.has_speed_ref = gen() % 2 == 0;
        s.speed_ref.has_joints = true;
        s.speed_ref.joints = random_values(gen, 6);
        unsigned char buffer[512];
        std::size_t written = 0;
        ASSERT_EQ(encode_egm_sensor(s, buffer, sizeof buffer, written), EgmEncodeStatus::kOk);
        EgmSensor d;
        ASSERT_EQ(sim::decode_egm_sensor(buffer, written, d), EgmDecodeStatus::kOk);
        EXPECT_EQ(d.header.seqno, s.header.seqno);
        EXPECT_EQ(d.header.tm, s.header.tm);
        EXPECT_EQ(d.header.mtype, EgmMessageType::kCorrection);
        expect_same(d.planned.joints, s.planned.joints);
        EXPECT_EQ(d.has_speed_ref, s.has_speed_ref);
        if (s.has_speed_ref) expect_same(d.speed_ref.joints, s.speed_ref.joints);
    }
}

TEST(SimEgmCodec, SameBytesAsTheTestRobotPeer) {
    test::TestRobotMessage t;
    t.seqno = 77;
    t.tm = 1234;
    t.clock_sec = 1;
    t.clock_usec = 234000;
    EgmRobot r;
    r.has_header = true;
    r.header = {true, 77, true, 1234, true, EgmMessageType::kData};
    r.has_feedback = true;
    r.feedback.has_joints = true;
    for (const double j : t.joints_deg) (void)r.feedback.joints.push(j);
    r.feedback.has_time = true;
    r.feedback.time = {1, 234000};
    r.has_motor_state = r.has_mci_state = r.has_rapid_exec_state = true;
    r.motor_state = EgmMotorState::kOn;
    r.mci_state = EgmMciState::kRunning;
    r.rapid_exec_state = EgmRapidExecState::kRunning;
    EXPECT_EQ(sim::encode_egm_robot(r), test::encode_test_robot_message(t));
}

}  // namespace
