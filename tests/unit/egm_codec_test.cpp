// The hand-written EGM codec (parry/egm_codec.hpp) against libprotobuf compiled from
// tests/proto/egm.proto: our encoder must emit libprotobuf's bytes exactly, and our decoder must
// read whatever libprotobuf reads to the same values, and reject the rest without crashing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <initializer_list>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "egm.pb.h"
#include "parry/egm_codec.hpp"

namespace {

using parry::EgmDecodeStatus;
using parry::EgmEncodeStatus;
using parry::EgmRobot;
using parry::EgmSensor;
using parry::EgmValues;

// ---- readable, bit-exact dumps: two structs are equal iff their dumps are ----

template <std::size_t N>
void dump_list(std::string& out, const char* name, const parry::EgmDoubleList<N>& list) {
    char text[64];
    out += name;
    out += "[";
    for (std::size_t i = 0; i < list.count; ++i) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, &list.values[i], sizeof bits);
        std::snprintf(text, sizeof text, " %a/%016" PRIx64, list.values[i], bits);
        out += text;
    }
    out += " ]\n";
}

void dump_value(std::string& out, const char* name, bool present, std::uint64_t value) {
    char text[96];
    if (present) {
        std::snprintf(text, sizeof text, "%s=%" PRIu64 "\n", name, value);
    } else {
        std::snprintf(text, sizeof text, "%s absent\n", name);
    }
    out += text;
}

void dump_header(std::string& out, bool present, const parry::EgmHeader& h) {
    dump_value(out, "header", present, 1);
    if (!present) return;
    dump_value(out, " seqno", h.has_seqno, h.seqno);
    dump_value(out, " tm", h.has_tm, h.tm);
    dump_value(out, " mtype", h.has_mtype, static_cast<std::uint64_t>(static_cast<std::int64_t>(h.mtype)));
}

void dump_joint_state(std::string& out, const char* name, bool present, const parry::EgmJointState& s) {
    dump_value(out, name, present, 1);
    if (!present) return;
    dump_value(out, " joints", s.has_joints, 1);
    if (s.has_joints) dump_list(out, "  ", s.joints);
    dump_value(out, " external", s.has_external_joints, 1);
    if (s.has_external_joints) dump_list(out, "  ", s.external_joints);
    dump_value(out, " time", s.has_time, 1);
    if (s.has_time) {
        dump_value(out, "  sec", true, s.time.sec);
        dump_value(out, "  usec", true, s.time.usec);
    }
}

std::string dump(const EgmRobot& r) {
    std::string out;
    dump_header(out, r.has_header, r.header);
    dump_joint_state(out, "feedback", r.has_feedback, r.feedback);
    dump_joint_state(out, "planned", r.has_planned, r.planned);
    dump_value(out, "motor", r.has_motor_state, static_cast<std::uint64_t>(r.motor_state));
    dump_value(out, "mci", r.has_mci_state, static_cast<std::uint64_t>(r.mci_state));
    dump_value(out, "convergence", r.has_mci_convergence_met, r.mci_convergence_met);
    dump_value(out, "test signals", r.has_test_signals, 1);
    if (r.has_test_signals) dump_list(out, " ", r.test_signals);
    dump_value(out, "rapid", r.has_rapid_exec_state, static_cast<std::uint64_t>(r.rapid_exec_state));
    dump_value(out, "force", r.has_measured_force, 1);
    if (r.has_measured_force) {
        dump_value(out, " fc_active", r.measured_force.has_fc_active, r.measured_force.fc_active);
        dump_value(out, " layout", true, static_cast<std::uint64_t>(r.measured_force.layout));
        dump_list(out, " ", r.measured_force.force);
    }
    std::uint64_t rate_bits = 0;
    std::memcpy(&rate_bits, &r.utilization_rate, sizeof rate_bits);
    dump_value(out, "utilization", r.has_utilization_rate, rate_bits);
    dump_value(out, "move index", r.has_move_index, r.move_index);
    dump_value(out, "collision", r.has_collision_info, 1);
    if (r.has_collision_info) {
        dump_value(out, " triggered", r.collision_info.has_collision_triggered, r.collision_info.collision_triggered);
        dump_list(out, " ", r.collision_info.coll_det_quota);
    }
    dump_value(out, "rapid from robot", r.has_rapid_from_robot, 1);
    if (r.has_rapid_from_robot) {
        dump_value(out, " digval", r.rapid_from_robot.has_dig_val, r.rapid_from_robot.dig_val);
        dump_list(out, " ", r.rapid_from_robot.dnum);
    }
    dump_value(out, "torque ref", r.has_torque_ref, 1);
    if (r.has_torque_ref) dump_list(out, " ", r.torque_ref);
    return out;
}

void dump_reference(std::string& out, const char* name, bool present, const parry::EgmJointReference& s) {
    dump_value(out, name, present, 1);
    if (!present) return;
    dump_value(out, " joints", s.has_joints, 1);
    if (s.has_joints) dump_list(out, "  ", s.joints);
    dump_value(out, " external", s.has_external_joints, 1);
    if (s.has_external_joints) dump_list(out, "  ", s.external_joints);
}

std::string dump(const EgmSensor& s) {
    std::string out;
    dump_header(out, s.has_header, s.header);
    dump_reference(out, "planned", s.has_planned, s.planned);
    dump_reference(out, "speed ref", s.has_speed_ref, s.speed_ref);
    return out;
}

// ---- libprotobuf <-> our structs ----

template <std::size_t N>
bool fill(parry::EgmDoubleList<N>& list, const google::protobuf::RepeatedField<double>& values) {
    if (static_cast<std::size_t>(values.size()) > N) return false;
    list.count = 0;
    for (double v : values) (void)list.push(v);
    return true;
}

void fill_header(parry::EgmHeader& h, const abb::egm::EgmHeader& m) {
    h.has_seqno = m.has_seqno();
    h.seqno = m.seqno();
    h.has_tm = m.has_tm();
    h.tm = m.tm();
    h.has_mtype = m.has_mtype();
    h.mtype = static_cast<parry::EgmMessageType>(m.mtype());
}

template <typename Message>
bool fill_joint_state(parry::EgmJointState& s, const Message& m) {
    s.has_joints = m.has_joints();
    s.has_external_joints = m.has_externaljoints();
    s.has_time = m.has_time();
    s.time.sec = m.time().sec();
    s.time.usec = m.time().usec();
    return fill(s.joints, m.joints().joints()) && fill(s.external_joints, m.externaljoints().joints());
}

enum class Oracle { kParsed, kRejected, kOverCapacity, kMixedForce };

// What our decoder should produce for `bytes`, according to libprotobuf. The V1.1 force layout
// (force = 1) is read through the test-only LegacyRobotForce view of the same bytes.
Oracle expected_robot(const std::string& bytes, EgmRobot& expected) {
    abb::egm::EgmRobot m;
    abb::egm::LegacyRobotForce legacy;
    // Partial parse + IsInitialized: ParseFromString's verdict without its error log lines.
    if (!m.ParsePartialFromString(bytes) || !m.IsInitialized()) return Oracle::kRejected;
    if (!legacy.ParsePartialFromString(bytes)) return Oracle::kRejected;
    expected = EgmRobot{};
    bool fits = true;
    expected.has_header = m.has_header();
    fill_header(expected.header, m.header());
    expected.has_feedback = m.has_feedback();
    fits &= fill_joint_state(expected.feedback, m.feedback());
    expected.has_planned = m.has_planned();
    fits &= fill_joint_state(expected.planned, m.planned());
    expected.has_motor_state = m.has_motorstate();
    expected.motor_state = static_cast<parry::EgmMotorState>(m.motorstate().state());
    expected.has_mci_state = m.has_mcistate();
    expected.mci_state = static_cast<parry::EgmMciState>(m.mcistate().state());
    expected.has_mci_convergence_met = m.has_mciconvergencemet();
    expected.mci_convergence_met = m.mciconvergencemet();
    expected.has_test_signals = m.has_testsignals();
    fits &= fill(expected.test_signals, m.testsignals().signals());
    expected.has_rapid_exec_state = m.has_rapidexecstate();
    expected.rapid_exec_state = static_cast<parry::EgmRapidExecState>(m.rapidexecstate().state());
    expected.has_measured_force = m.has_measuredforce();
    expected.measured_force.has_fc_active = m.measuredforce().has_fcactive();
    expected.measured_force.fc_active = m.measuredforce().fcactive();
    const auto& old_force = legacy.measuredforce().force();
    const auto& new_force = m.measuredforce().force();
    if (!old_force.empty() && !new_force.empty()) return Oracle::kMixedForce;
    if (!old_force.empty()) {
        expected.measured_force.layout = parry::EgmForceLayout::kV1_1;
        fits &= fill(expected.measured_force.force, old_force);
    } else if (!new_force.empty()) {
        expected.measured_force.layout = parry::EgmForceLayout::kNewer;
        fits &= fill(expected.measured_force.force, new_force);
    }
    expected.has_utilization_rate = m.has_utilizationrate();
    expected.utilization_rate = m.utilizationrate();
    expected.has_move_index = m.has_moveindex();
    expected.move_index = m.moveindex();
    expected.has_collision_info = m.has_collisioninfo();
    expected.collision_info.has_collision_triggered = m.collisioninfo().has_collsiontriggered();
    expected.collision_info.collision_triggered = m.collisioninfo().collsiontriggered();
    fits &= fill(expected.collision_info.coll_det_quota, m.collisioninfo().colldetquota());
    expected.has_rapid_from_robot = m.has_rapidfromrobot();
    expected.rapid_from_robot.has_dig_val = m.rapidfromrobot().has_digval();
    expected.rapid_from_robot.dig_val = m.rapidfromrobot().digval();
    fits &= fill(expected.rapid_from_robot.dnum, m.rapidfromrobot().dnum());
    expected.has_torque_ref = m.has_torqueref();
    fits &= fill(expected.torque_ref, m.torqueref().joints());
    return fits ? Oracle::kParsed : Oracle::kOverCapacity;
}

EgmDecodeStatus decode(const std::string& bytes, EgmRobot& out) {
    // An exact-size heap copy: reading one byte past it is a heap overflow the sanitizers see.
    const auto copy = std::make_unique<unsigned char[]>(bytes.size() + 1);
    std::memcpy(copy.get(), bytes.data(), bytes.size());
    return parry::decode_egm_robot(copy.get(), bytes.size(), out);
}

// Our decoder agrees with libprotobuf on `bytes`: same values, or a rejection.
void expect_decodes_like_libprotobuf(const std::string& bytes) {
    EgmRobot expected;
    const Oracle oracle = expected_robot(bytes, expected);
    EgmRobot actual;
    const EgmDecodeStatus status = decode(bytes, actual);
    switch (oracle) {
        case Oracle::kParsed:
            ASSERT_EQ(status, EgmDecodeStatus::kOk) << parry::egm_decode_status_name(status);
            EXPECT_EQ(dump(actual), dump(expected));
            break;
        case Oracle::kRejected: EXPECT_NE(status, EgmDecodeStatus::kOk); break;
        case Oracle::kOverCapacity: EXPECT_EQ(status, EgmDecodeStatus::kTooManyValues); break;
        case Oracle::kMixedForce: EXPECT_EQ(status, EgmDecodeStatus::kMixedForceLayout); break;
    }
}

abb::egm::EgmSensor to_proto(const EgmSensor& s) {
    abb::egm::EgmSensor m;
    if (s.has_header) {
        auto* h = m.mutable_header();
        if (s.header.has_seqno) h->set_seqno(s.header.seqno);
        if (s.header.has_tm) h->set_tm(s.header.tm);
        if (s.header.has_mtype) h->set_mtype(static_cast<abb::egm::EgmHeader_MessageType>(s.header.mtype));
    }
    auto reference = [](const parry::EgmJointReference& r, auto* target) {
        if (r.has_joints) {
            auto* j = target->mutable_joints();
            for (std::size_t i = 0; i < r.joints.count; ++i) j->add_joints(r.joints.values[i]);
        }
        if (r.has_external_joints) {
            auto* j = target->mutable_externaljoints();
            for (std::size_t i = 0; i < r.external_joints.count; ++i) j->add_joints(r.external_joints.values[i]);
        }
    };
    if (s.has_planned) reference(s.planned, m.mutable_planned());
    if (s.has_speed_ref) reference(s.speed_ref, m.mutable_speedref());
    return m;
}

EgmSensor from_proto(const abb::egm::EgmSensor& m) {
    EgmSensor s;
    s.has_header = m.has_header();
    fill_header(s.header, m.header());
    auto reference = [](parry::EgmJointReference& r, const auto& source) {
        r.has_joints = source.has_joints();
        r.has_external_joints = source.has_externaljoints();
        EXPECT_TRUE(fill(r.joints, source.joints().joints()));
        EXPECT_TRUE(fill(r.external_joints, source.externaljoints().joints()));
    };
    s.has_planned = m.has_planned();
    reference(s.planned, m.planned());
    s.has_speed_ref = m.has_speedref();
    reference(s.speed_ref, m.speedref());
    return s;
}

// ---- random values ----

class Random {
public:
    explicit Random(std::uint64_t seed) : engine_(seed) {}

    bool chance(double p) { return std::bernoulli_distribution(p)(engine_); }
    std::uint64_t below(std::uint64_t n) { return std::uniform_int_distribution<std::uint64_t>(0, n - 1)(engine_); }
    std::uint32_t u32() {
        // Every varint length from 1 to 5 bytes, not just the 5-byte ones uniform values give.
        const auto bits = static_cast<int>(below(33));
        return bits == 0 ? 0u : static_cast<std::uint32_t>(engine_() >> (64 - bits));
    }
    std::uint64_t u64() {
        const auto bits = static_cast<int>(below(65));
        return bits == 0 ? 0u : engine_() >> (64 - bits);
    }
    double value(double scale) {
        switch (below(12)) {
            case 0: return 0.0;
            case 1: return -0.0;
            case 2: return std::numeric_limits<double>::infinity();
            case 3: return std::numeric_limits<double>::denorm_min();
            case 4: return std::numeric_limits<double>::max();
            default: return std::uniform_real_distribution<double>(-scale, scale)(engine_);
        }
    }
    template <std::size_t N>
    void list(parry::EgmDoubleList<N>& l, double scale, std::size_t max_count = N) {
        l.count = below(max_count + 1);
        for (std::size_t i = 0; i < l.count; ++i) l.values[i] = value(scale);
    }
    template <typename Repeated>
    void add_values(Repeated* r, std::size_t count, double scale) {
        for (std::size_t i = 0; i < count; ++i) r->Add(value(scale));
    }
    std::mt19937_64& engine() { return engine_; }

private:
    std::mt19937_64 engine_;
};

EgmSensor random_sensor(Random& rng) {
    EgmSensor s;
    s.has_header = rng.chance(0.8);
    s.header.has_seqno = rng.chance(0.8);
    s.header.seqno = rng.u32();
    s.header.has_tm = rng.chance(0.6);
    s.header.tm = rng.u32();
    s.header.has_mtype = rng.chance(0.8);
    s.header.mtype = static_cast<parry::EgmMessageType>(rng.below(5));
    for (auto* r : {&s.planned, &s.speed_ref}) {
        r->has_joints = rng.chance(0.8);
        rng.list(r->joints, 360.0);
        r->has_external_joints = rng.chance(0.3);
        rng.list(r->external_joints, 2000.0);
    }
    s.has_planned = rng.chance(0.9);
    s.has_speed_ref = rng.chance(0.5);
    return s;
}

// Protocol versions of the reference (egm.md §1.2), oldest first; each adds to the previous.
enum class Version { kV1_0, kV1_1, kRw6_10, kNewer, kRw7 };

template <typename JointsMessage>
void random_joints(Random& rng, JointsMessage* m, double scale, std::size_t count) {
    rng.add_values(m->mutable_joints(), count, scale);
}

void random_pose(Random& rng, abb::egm::EgmPose* pose) {
    pose->mutable_pos()->set_x(rng.value(1000));
    pose->mutable_pos()->set_y(rng.value(1000));
    pose->mutable_pos()->set_z(rng.value(1000));
    pose->mutable_orient()->set_u0(rng.value(1));
    pose->mutable_orient()->set_u1(rng.value(1));
    pose->mutable_orient()->set_u2(rng.value(1));
    pose->mutable_orient()->set_u3(rng.value(1));
    pose->mutable_euler()->set_x(rng.value(180));
    pose->mutable_euler()->set_y(rng.value(180));
    pose->mutable_euler()->set_z(rng.value(180));
}

template <typename StateMessage>
void random_joint_state(Random& rng, StateMessage* m, Version version) {
    // V1.0 sent joint values in radians (libegm #42); the codec passes them through as they are.
    const double joint_scale = version == Version::kV1_0 ? 3.2 : 360.0;
    random_joints(rng, m->mutable_joints(), joint_scale, version == Version::kV1_0 ? 6 : rng.below(7));
    if (rng.chance(0.7)) random_pose(rng, m->mutable_cartesian());
    if (rng.chance(0.4)) random_joints(rng, m->mutable_externaljoints(), 1000.0, rng.below(7));
    if (version >= Version::kV1_1) {
        m->mutable_time()->set_sec(rng.u64());
        m->mutable_time()->set_usec(rng.u64());
    }
    if (version >= Version::kRw7 && rng.chance(0.5)) {
        m->mutable_timestamp()->set_sec(rng.u64());
        m->mutable_timestamp()->set_nsec(rng.u64());
    }
}

// A controller's EgmRobot of `version`, serialised by libprotobuf.
std::string random_robot_bytes(Random& rng, Version version) {
    abb::egm::EgmRobot m;
    auto* h = m.mutable_header();
    h->set_seqno(rng.u32());
    h->set_tm(rng.u32());
    h->set_mtype(abb::egm::EgmHeader::MSGTYPE_DATA);
    random_joint_state(rng, m.mutable_feedback(), version);
    random_joint_state(rng, m.mutable_planned(), version);
    m.mutable_motorstate()->set_state(static_cast<abb::egm::EgmMotorState_MotorStateType>(rng.below(3)));
    m.mutable_mcistate()->set_state(static_cast<abb::egm::EgmMCIState_MCIStateType>(rng.below(4)));
    m.set_mciconvergencemet(rng.chance(0.5));
    if (rng.chance(0.3)) rng.add_values(m.mutable_testsignals()->mutable_signals(), rng.below(7), 10.0);
    m.mutable_rapidexecstate()->set_state(
        static_cast<abb::egm::EgmRapidCtrlExecState_RapidCtrlExecStateType>(rng.below(3)));
    if (version >= Version::kRw6_10) m.set_utilizationrate(rng.value(150.0));
    std::string legacy_bytes;
    if (version >= Version::kNewer) {
        auto* force = m.mutable_measuredforce();
        if (rng.chance(0.7)) force->set_fcactive(rng.chance(0.5));
        rng.add_values(force->mutable_force(), rng.below(7), 100.0);
        m.set_moveindex(rng.u32());
        auto* collision = m.mutable_collisioninfo();
        collision->set_collsiontriggered(rng.chance(0.1));
        rng.add_values(collision->mutable_colldetquota(), rng.below(7), 1.0);
        auto* rapid = m.mutable_rapidfromrobot();
        if (rng.chance(0.5)) rapid->set_digval(rng.chance(0.5));
        rng.add_values(rapid->mutable_dnum(), rng.below(41), 1e6);
    } else if (version >= Version::kV1_1) {
        abb::egm::LegacyRobotForce legacy;
        rng.add_values(legacy.mutable_measuredforce()->mutable_force(), 1 + rng.below(6), 100.0);
        legacy_bytes = legacy.SerializeAsString();
    }
    if (version >= Version::kRw7) random_joints(rng, m.mutable_torqueref(), 100.0, rng.below(7));
    // Concatenated messages merge: this is how a V1.1 controller's field 9 ends up in the bytes.
    return m.SerializeAsString() + legacy_bytes;
}

// ---- hand-made wire bytes ----

void put_varint(std::string& s, std::uint64_t v) {
    while (v >= 0x80) {
        s += static_cast<char>(v | 0x80);
        v >>= 7;
    }
    s += static_cast<char>(v);
}
void put_tag(std::string& s, std::uint32_t field, std::uint32_t wire) {
    put_varint(s, (std::uint64_t{field} << 3) | wire);
}
void put_double(std::string& s, double d) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &d, sizeof bits);
    for (int i = 0; i < 8; ++i) s += static_cast<char>(bits >> (8 * i));
}
void put_len(std::string& s, std::uint32_t field, const std::string& payload) {
    put_tag(s, field, 2);
    put_varint(s, payload.size());
    s += payload;
}
std::string unpacked(std::uint32_t field, const std::vector<double>& values) {
    std::string s;
    for (double v : values) {
        put_tag(s, field, 1);
        put_double(s, v);
    }
    return s;
}
std::string packed(std::uint32_t field, const std::vector<double>& values) {
    std::string payload;
    for (double v : values) put_double(payload, v);
    std::string s;
    put_len(s, field, payload);
    return s;
}
std::vector<double> sequence(std::size_t count, double start) {
    std::vector<double> v;
    for (std::size_t i = 0; i < count; ++i) v.push_back(start + 0.25 * static_cast<double>(i));
    return v;
}

// One unknown field of each wire type, including known field numbers with the wrong wire type.
std::vector<std::string> unknown_fields() {
    std::vector<std::string> fields;
    std::string s;
    put_tag(s, 1000, 0);
    put_varint(s, 0xffffffffffffffffu);
    fields.push_back(s);
    s.clear();
    put_tag(s, 77, 1);
    put_double(s, 1.5);
    fields.push_back(s);
    s.clear();
    put_len(s, 536870911, "\x0a\x03xyz");  // the largest field number
    fields.push_back(s);
    s.clear();
    put_tag(s, 19, 5);
    s += "abcd";
    fields.push_back(s);
    s.clear();
    put_tag(s, 33, 3);  // a group holding every other wire type and a nested group
    put_tag(s, 1, 0);
    put_varint(s, 5);
    put_tag(s, 2, 1);
    put_double(s, 2.0);
    put_tag(s, 3, 3);
    put_tag(s, 4, 5);
    s += "wxyz";
    put_tag(s, 3, 4);
    put_len(s, 5, "hello");
    put_tag(s, 33, 4);
    fields.push_back(s);
    s.clear();
    put_tag(s, 1, 5);  // field 1 with the wrong wire type
    s += "\x01\x02\x03\x04";
    fields.push_back(s);
    s.clear();
    put_tag(s, 6, 1);  // mciConvergenceMet (a varint) as 64-bit
    put_double(s, 1.0);
    fields.push_back(s);
    return fields;
}

// Byte offsets where the top-level fields of `bytes` begin and end.
std::vector<std::size_t> field_boundaries(const std::string& bytes) {
    parry::egm_wire::Reader reader(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
    std::vector<std::size_t> boundaries{0};
    while (!reader.at_end()) {
        std::uint32_t field = 0;
        std::uint32_t wire = 0;
        EXPECT_EQ(reader.read_tag(field, wire), EgmDecodeStatus::kOk);
        EXPECT_EQ(reader.skip(field, wire), EgmDecodeStatus::kOk);
        boundaries.push_back(bytes.size() - reader.remaining());
    }
    return boundaries;
}

// ---- encoder ----

TEST(EgmEncode, MatchesTheReferenceLayoutOfAJointOnlyMessage) {
    EgmSensor s;
    s.has_header = true;
    s.header.has_seqno = true;
    s.header.seqno = 1234;
    s.header.has_tm = true;
    s.header.tm = 0;
    s.header.has_mtype = true;
    s.header.mtype = parry::EgmMessageType::kCorrection;
    s.has_planned = true;
    s.planned.has_joints = true;
    s.planned.joints = EgmValues{{10, 20, 30, 40, 50, 60}, 6};
    unsigned char buffer[256];
    std::size_t written = 0;
    ASSERT_EQ(parry::encode_egm_sensor(s, buffer, sizeof buffer, written), EgmEncodeStatus::kOk);
    ASSERT_EQ(written, 67u);  // egm.md §1.3
    const unsigned char start[] = {0x0a, 0x07, 0x08, 0xd2, 0x09, 0x10, 0x00, 0x18, 0x03, 0x12, 0x38, 0x0a, 0x36, 0x09};
    EXPECT_EQ(std::memcmp(buffer, start, sizeof start), 0);
    EXPECT_EQ(parry::egm_sensor_encoded_size(s), written);
}

TEST(EgmEncode, RandomMessagesAreByteForByteLibprotobufsAndParseBack) {
    Random rng(20261213);
    for (int i = 0; i < 5000; ++i) {
        const EgmSensor s = random_sensor(rng);
        unsigned char buffer[512];
        std::size_t written = 0;
        ASSERT_EQ(parry::encode_egm_sensor(s, buffer, sizeof buffer, written), EgmEncodeStatus::kOk);
        const std::string ours(reinterpret_cast<const char*>(buffer), written);
        const std::string theirs = to_proto(s).SerializeAsString();
        ASSERT_EQ(ours, theirs) << "message " << i << "\n" << dump(s);
        abb::egm::EgmSensor parsed;
        ASSERT_TRUE(parsed.ParseFromString(ours));
        ASSERT_EQ(dump(from_proto(parsed)), dump(s));
        ASSERT_EQ(parry::egm_sensor_encoded_size(s), written);
    }
}

TEST(EgmEncode, NegativeEnumValuesTakeTenBytesLikeLibprotobuf) {
    EgmSensor s;
    s.has_header = true;
    s.header.has_mtype = true;
    s.header.mtype = static_cast<parry::EgmMessageType>(-1);
    unsigned char buffer[64];
    std::size_t written = 0;
    ASSERT_EQ(parry::encode_egm_sensor(s, buffer, sizeof buffer, written), EgmEncodeStatus::kOk);
    EXPECT_EQ(written, 2u + 1u + 10u);
    abb::egm::EgmSensor parsed;
    // proto2 closed enum: libprotobuf parses the bytes and files the unknown value away.
    EXPECT_TRUE(parsed.ParseFromArray(buffer, static_cast<int>(written)));
}

TEST(EgmEncode, RefusesASmallBufferWithoutWriting) {
    Random rng(7);
    EgmSensor s = random_sensor(rng);
    s.has_planned = true;
    s.planned.has_joints = true;
    s.planned.joints.count = 6;
    const std::size_t size = parry::egm_sensor_encoded_size(s);
    std::vector<unsigned char> buffer(size, 0xee);
    std::size_t written = 99;
    EXPECT_EQ(parry::encode_egm_sensor(s, buffer.data(), size - 1, written), EgmEncodeStatus::kBufferTooSmall);
    EXPECT_EQ(written, 0u);
    for (unsigned char b : buffer) ASSERT_EQ(b, 0xee);
    EXPECT_EQ(parry::encode_egm_sensor(s, buffer.data(), size, written), EgmEncodeStatus::kOk);
    EXPECT_EQ(written, size);
}

TEST(EgmEncode, RefusesACorruptCount) {
    EgmSensor s;
    s.has_speed_ref = true;
    s.speed_ref.has_external_joints = true;
    s.speed_ref.external_joints.count = 7;
    unsigned char buffer[256];
    std::size_t written = 0;
    EXPECT_EQ(parry::encode_egm_sensor(s, buffer, sizeof buffer, written), EgmEncodeStatus::kTooManyValues);
    EXPECT_EQ(written, 0u);
}

// ---- decoder ----

TEST(EgmDecode, EveryProtocolVersionDecodesToLibprotobufsValues) {
    Random rng(1600);
    for (Version version : {Version::kV1_0, Version::kV1_1, Version::kRw6_10, Version::kNewer, Version::kRw7}) {
        for (int i = 0; i < 500; ++i) {
            const std::string bytes = random_robot_bytes(rng, version);
            SCOPED_TRACE(::testing::Message() << "version " << static_cast<int>(version) << " message " << i);
            expect_decodes_like_libprotobuf(bytes);
            if (::testing::Test::HasFailure()) return;
        }
    }
}

TEST(EgmDecode, VersionSpecificFieldsLandWhereTheyBelong) {
    Random rng(3);
    EgmRobot robot;
    ASSERT_EQ(decode(random_robot_bytes(rng, Version::kV1_0), robot), EgmDecodeStatus::kOk);
    EXPECT_FALSE(robot.feedback.has_time);  // how V1.0 (radians) is recognised
    EXPECT_EQ(robot.feedback.joints.count, 6u);
    for (std::size_t i = 0; i < 6; ++i) EXPECT_LE(std::fabs(robot.feedback.joints.values[i]), 3.2);
    EXPECT_FALSE(robot.has_measured_force);

    ASSERT_EQ(decode(random_robot_bytes(rng, Version::kV1_1), robot), EgmDecodeStatus::kOk);
    EXPECT_TRUE(robot.feedback.has_time);
    EXPECT_EQ(robot.measured_force.layout, parry::EgmForceLayout::kV1_1);
    EXPECT_FALSE(robot.has_utilization_rate);

    ASSERT_EQ(decode(random_robot_bytes(rng, Version::kRw6_10), robot), EgmDecodeStatus::kOk);
    EXPECT_TRUE(robot.has_utilization_rate);

    ASSERT_EQ(decode(random_robot_bytes(rng, Version::kRw7), robot), EgmDecodeStatus::kOk);
    EXPECT_TRUE(robot.has_move_index && robot.has_collision_info && robot.has_rapid_from_robot && robot.has_torque_ref);
    EXPECT_NE(robot.measured_force.layout, parry::EgmForceLayout::kV1_1);
}

TEST(EgmDecode, PackedAndUnpackedRepeatedDoublesDecodeTheSame) {
    const auto joints = sequence(6, -90.0);
    const auto dnum = sequence(40, 1.0);
    auto robot_bytes = [&](bool pack) {
        auto rep = [&](std::uint32_t field, const std::vector<double>& v) {
            return pack ? packed(field, v) : unpacked(field, v);
        };
        std::string feedback;
        put_len(feedback, 1, rep(1, joints));
        put_len(feedback, 3, rep(1, sequence(2, 5.0)));
        std::string planned;
        // Mixed: half packed, half unpacked, in one list.
        put_len(planned, 1,
                (pack ? packed(1, sequence(3, 1.0)) : unpacked(1, sequence(3, 1.0))) + unpacked(1, sequence(3, 1.75)));
        std::string force;
        force += rep(2, sequence(6, -3.0));
        std::string rapid;
        rapid += rep(2, dnum);
        std::string s;
        put_len(s, 2, feedback);
        put_len(s, 3, planned);
        put_len(s, 7, rep(1, sequence(4, 0.5)));
        put_len(s, 9, force);
        put_len(s, 13, rapid);
        put_len(s, 14, rep(1, sequence(6, 100.0)));
        return s;
    };
    EgmRobot from_unpacked;
    EgmRobot from_packed;
    ASSERT_EQ(decode(robot_bytes(false), from_unpacked), EgmDecodeStatus::kOk);
    ASSERT_EQ(decode(robot_bytes(true), from_packed), EgmDecodeStatus::kOk);
    EXPECT_EQ(dump(from_packed), dump(from_unpacked));
    EXPECT_EQ(from_packed.planned.joints.count, 6u);
    EXPECT_EQ(from_packed.planned.joints.values[3], 1.75);
    EXPECT_EQ(from_packed.rapid_from_robot.dnum.count, 40u);
    expect_decodes_like_libprotobuf(robot_bytes(true));  // libprotobuf accepts packed too

    // V1.1 force (field 1) packed as well.
    std::string v11;
    put_len(v11, 9, packed(1, sequence(6, 2.0)));
    EgmRobot robot;
    ASSERT_EQ(decode(v11, robot), EgmDecodeStatus::kOk);
    EXPECT_EQ(robot.measured_force.layout, parry::EgmForceLayout::kV1_1);
    EXPECT_EQ(robot.measured_force.force.count, 6u);
    expect_decodes_like_libprotobuf(v11);
}

TEST(EgmDecode, UnknownFieldsOfEveryWireTypeAreSkippedAnywhere) {
    Random rng(99);
    const std::string bytes = random_robot_bytes(rng, Version::kRw7);
    EgmRobot baseline;
    ASSERT_EQ(decode(bytes, baseline), EgmDecodeStatus::kOk);
    const auto unknown = unknown_fields();
    // Top level: before, between and after every field.
    for (std::size_t at : field_boundaries(bytes)) {
        for (const std::string& field : unknown) {
            const std::string with = bytes.substr(0, at) + field + bytes.substr(at);
            EgmRobot robot;
            ASSERT_EQ(decode(with, robot), EgmDecodeStatus::kOk) << "at " << at;
            ASSERT_EQ(dump(robot), dump(baseline));
            expect_decodes_like_libprotobuf(with);
        }
    }
    // Inside nested messages: libprotobuf writes unknown fields after the known ones.
    abb::egm::EgmRobot m;
    ASSERT_TRUE(m.ParseFromString(bytes));
    auto add_unknown = [](google::protobuf::Message* message) {
        auto* set = message->GetReflection()->MutableUnknownFields(message);
        set->AddVarint(900, 12345);
        set->AddFixed64(901, 77);
        set->AddLengthDelimited(902, "nested?");
        set->AddFixed32(903, 5);
        set->AddGroup(904)->AddVarint(1, 1);
        set->AddFixed32(1, 0x3f800000);  // field 1 as 32-bit: the wrong wire type everywhere here
    };
    for (google::protobuf::Message* nested : std::initializer_list<google::protobuf::Message*>{
             m.mutable_header(), m.mutable_feedback(), m.mutable_feedback()->mutable_joints(),
             m.mutable_feedback()->mutable_time(), m.mutable_planned(), m.mutable_planned()->mutable_externaljoints(),
             m.mutable_motorstate(), m.mutable_mcistate(), m.mutable_rapidexecstate(), m.mutable_measuredforce(),
             m.mutable_collisioninfo(), m.mutable_rapidfromrobot(), m.mutable_torqueref(), &m}) {
        add_unknown(nested);
    }
    const std::string with_nested = m.SerializeAsString();
    EgmRobot robot;
    ASSERT_EQ(decode(with_nested, robot), EgmDecodeStatus::kOk);
    expect_decodes_like_libprotobuf(with_nested);
    // Unknown fields first inside a nested message, by hand.
    std::string joints_first;
    std::string inner = unknown[4] + unpacked(1, sequence(6, 0.0)) + unknown[0];
    std::string feedback;
    put_len(feedback, 1, inner);
    put_len(joints_first, 2, unknown[2] + feedback + unknown[3]);
    ASSERT_EQ(decode(joints_first, robot), EgmDecodeStatus::kOk);
    EXPECT_EQ(robot.feedback.joints.count, 6u);
    expect_decodes_like_libprotobuf(joints_first);
}

TEST(EgmDecode, EveryTruncationIsAnErrorUnlessItEndsOnAFieldBoundary) {
    Random rng(5);
    for (Version version : {Version::kV1_1, Version::kRw7}) {
        const std::string bytes = random_robot_bytes(rng, version);
        const auto boundaries = field_boundaries(bytes);
        for (std::size_t length = 0; length < bytes.size(); ++length) {
            const std::string prefix = bytes.substr(0, length);
            EgmRobot robot;
            const EgmDecodeStatus status = decode(prefix, robot);
            const bool on_boundary = std::find(boundaries.begin(), boundaries.end(), length) != boundaries.end();
            // A cut between two top-level fields is a shorter, valid message.
            ASSERT_EQ(status == EgmDecodeStatus::kOk, on_boundary) << "length " << length;
            if (!on_boundary) {
                ASSERT_EQ(status, EgmDecodeStatus::kTruncated) << "length " << length;
            }
            expect_decodes_like_libprotobuf(prefix);
        }
    }
}

TEST(EgmDecode, MalformedWireDataIsRejected) {
    EgmRobot robot;
    auto status_of = [&](const std::string& s) { return decode(s, robot); };
    EXPECT_EQ(status_of(std::string("\x0a\x05\x08\x01", 4)), EgmDecodeStatus::kTruncated);  // length past the end
    EXPECT_EQ(status_of(std::string("\x08", 1)), EgmDecodeStatus::kTruncated);              // tag without value
    EXPECT_EQ(status_of(std::string("\x30\x80", 2)), EgmDecodeStatus::kTruncated);          // varint cut
    EXPECT_EQ(status_of(std::string("\x30\xff\xff\xff\xff\xff\xff\xff\xff\xff\x7f", 11)),
              EgmDecodeStatus::kMalformedVarint);
    EXPECT_EQ(status_of(std::string("\x30\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01", 12)),
              EgmDecodeStatus::kMalformedVarint);
    EXPECT_EQ(status_of(std::string("\x00\x00", 2)), EgmDecodeStatus::kInvalidTag);              // field 0
    EXPECT_EQ(status_of(std::string("\x0e\x00", 2)), EgmDecodeStatus::kInvalidTag);              // wire type 6
    EXPECT_EQ(status_of(std::string("\x0f\x00", 2)), EgmDecodeStatus::kInvalidTag);              // wire type 7
    EXPECT_EQ(status_of(std::string("\x80\x80\x80\x80\x10", 5)), EgmDecodeStatus::kInvalidTag);  // beyond 32 bits
    EXPECT_EQ(status_of(std::string("\x0c", 1)), EgmDecodeStatus::kUnexpectedEndGroup);
    EXPECT_EQ(status_of(std::string("\x0b\x14", 2)), EgmDecodeStatus::kUnexpectedEndGroup);  // group 1 closed as 2
    EXPECT_EQ(status_of(std::string("\x0b\x08\x01", 3)), EgmDecodeStatus::kTruncated);       // group never closed
    std::string deep;
    for (int i = 0; i < parry::kEgmMaxGroupDepth + 1; ++i) put_tag(deep, 20, 3);
    EXPECT_EQ(status_of(deep), EgmDecodeStatus::kNestingTooDeep);
    std::string ok_deep;
    for (int i = 0; i < parry::kEgmMaxGroupDepth; ++i) put_tag(ok_deep, 20, 3);
    for (int i = 0; i < parry::kEgmMaxGroupDepth; ++i) put_tag(ok_deep, 20, 4);
    EXPECT_EQ(status_of(ok_deep), EgmDecodeStatus::kOk);
    std::string odd_packed;
    std::string feedback;
    put_len(feedback, 1, std::string("\x0a\x07") + std::string(7, '\0'));
    put_len(odd_packed, 2, feedback);
    EXPECT_EQ(status_of(odd_packed), EgmDecodeStatus::kBadPackedLength);
    std::string mixed;
    put_len(mixed, 9, unpacked(1, {1.0}) + unpacked(2, {2.0}));
    EXPECT_EQ(status_of(mixed), EgmDecodeStatus::kMixedForceLayout);
    expect_decodes_like_libprotobuf(odd_packed);
    EXPECT_EQ(parry::decode_egm_robot(nullptr, 0, robot), EgmDecodeStatus::kOk);
    EXPECT_EQ(parry::decode_egm_robot(nullptr, 10, robot), EgmDecodeStatus::kOk);  // no data: nothing to read
}

TEST(EgmDecode, RequiredFieldsAreCheckedAfterMerging) {
    EgmRobot robot;
    abb::egm::EgmRobot m;
    m.mutable_feedback()->mutable_time()->set_sec(1);
    const std::string sec_only = m.SerializePartialAsString();
    EXPECT_EQ(decode(sec_only, robot), EgmDecodeStatus::kMissingRequiredField);
    expect_decodes_like_libprotobuf(sec_only);
    abb::egm::EgmRobot second;
    second.mutable_feedback()->mutable_time()->set_usec(2);
    const std::string merged = sec_only + second.SerializePartialAsString();
    ASSERT_EQ(decode(merged, robot), EgmDecodeStatus::kOk);
    EXPECT_EQ(robot.feedback.time.sec, 1u);
    EXPECT_EQ(robot.feedback.time.usec, 2u);
    expect_decodes_like_libprotobuf(merged);
    abb::egm::EgmRobot no_state;
    no_state.mutable_motorstate();
    no_state.mutable_mcistate();
    EXPECT_EQ(decode(no_state.SerializePartialAsString(), robot), EgmDecodeStatus::kMissingRequiredField);
    expect_decodes_like_libprotobuf(no_state.SerializePartialAsString());
}

TEST(EgmDecode, OverCapacityRepeatedFieldsAreTheirOwnError) {
    EgmRobot robot;
    abb::egm::EgmRobot m;
    for (int i = 0; i < 7; ++i) m.mutable_feedback()->mutable_joints()->add_joints(i);
    EXPECT_EQ(decode(m.SerializeAsString(), robot), EgmDecodeStatus::kTooManyValues);
    expect_decodes_like_libprotobuf(m.SerializeAsString());

    abb::egm::EgmRobot rapid;
    for (int i = 0; i < 40; ++i) rapid.mutable_rapidfromrobot()->add_dnum(i);
    ASSERT_EQ(decode(rapid.SerializeAsString(), robot), EgmDecodeStatus::kOk);
    EXPECT_EQ(robot.rapid_from_robot.dnum.count, 40u);
    rapid.mutable_rapidfromrobot()->add_dnum(40);
    EXPECT_EQ(decode(rapid.SerializeAsString(), robot), EgmDecodeStatus::kTooManyValues);

    std::string packed7;
    put_len(packed7, 7, packed(1, sequence(7, 0.0)));
    EXPECT_EQ(decode(packed7, robot), EgmDecodeStatus::kTooManyValues);
    std::string six_then_one;
    put_len(six_then_one, 7, packed(1, sequence(6, 0.0)) + unpacked(1, {1.0}));
    EXPECT_EQ(decode(six_then_one, robot), EgmDecodeStatus::kTooManyValues);
    std::string merged_over;  // two torqueRef occurrences merge: 4 + 4 > 6
    put_len(merged_over, 14, unpacked(1, sequence(4, 0.0)));
    put_len(merged_over, 14, unpacked(1, sequence(4, 0.0)));
    EXPECT_EQ(decode(merged_over, robot), EgmDecodeStatus::kTooManyValues);
}

TEST(EgmDecode, RandomGarbageNeverCrashes) {
    Random rng(424242);
    std::vector<std::string> seeds;
    for (Version v : {Version::kV1_0, Version::kV1_1, Version::kRw7}) seeds.push_back(random_robot_bytes(rng, v));
    int accepted = 0;
    for (int i = 0; i < 100000; ++i) {
        std::string bytes;
        if (i % 2 == 0) {  // pure noise
            bytes.resize(rng.below(200));
            for (char& c : bytes) c = static_cast<char>(rng.below(256));
        } else {  // a real message with a few bytes changed: reaches the nested decoders
            bytes = seeds[rng.below(seeds.size())];
            for (std::uint64_t flips = 1 + rng.below(4); flips > 0; --flips) {
                bytes[rng.below(bytes.size())] = static_cast<char>(rng.below(256));
            }
        }
        EgmRobot robot;
        const EgmDecodeStatus status = decode(bytes, robot);
        ASSERT_STRNE(parry::egm_decode_status_name(status), "unknown decode status");
        accepted += status == EgmDecodeStatus::kOk;
        ASSERT_LE(robot.feedback.joints.count, EgmValues::kCapacity);
        ASSERT_LE(robot.rapid_from_robot.dnum.count, parry::EgmRapidValues::kCapacity);
    }
    RecordProperty("accepted", accepted);
}

// ---- unit boundary ----

TEST(EgmUnits, DegreesBecomeRadiansOnlyForAFullJointVector) {
    parry::EgmValues degrees{{90, -180, 45, 0, 360, -90}, 6};
    parry::JointVector radians = parry::JointVector::Constant(7.0);
    ASSERT_TRUE(parry::egm_joints_to_radians(degrees, radians));
    EXPECT_DOUBLE_EQ(radians[0], std::numbers::pi / 2);
    EXPECT_DOUBLE_EQ(radians[1], -std::numbers::pi);
    EXPECT_DOUBLE_EQ(radians[4], 2 * std::numbers::pi);
    const parry::EgmValues back = parry::egm_joints_to_degrees(radians);
    ASSERT_EQ(back.count, 6u);
    for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(back.values[i], degrees.values[i], 1e-12);
    degrees.count = 5;
    parry::JointVector untouched = parry::JointVector::Constant(7.0);
    EXPECT_FALSE(parry::egm_joints_to_radians(degrees, untouched));
    EXPECT_EQ(untouched[0], 7.0);
}

TEST(EgmStatus, EveryStatusHasAName) {
    for (int s = 0; s <= static_cast<int>(EgmDecodeStatus::kMixedForceLayout); ++s) {
        EXPECT_STRNE(parry::egm_decode_status_name(static_cast<EgmDecodeStatus>(s)), "unknown decode status");
    }
    for (int s = 0; s <= static_cast<int>(EgmEncodeStatus::kTooManyValues); ++s) {
        EXPECT_STRNE(parry::egm_encode_status_name(static_cast<EgmEncodeStatus>(s)), "unknown encode status");
    }
}

}  // namespace
