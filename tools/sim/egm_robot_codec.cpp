#include "sim/egm_robot_codec.hpp"

namespace parry::sim {
namespace {

using egm_wire::kFixed64;
using egm_wire::kLengthDelimited;
using egm_wire::kVarint;

// A message under construction; sub-messages are built first, so their length is known.
class Message {
public:
    void varint_field(std::uint32_t field, std::uint64_t value) {
        tag(field, kVarint);
        varint(value);
    }
    void double_field(std::uint32_t field, double value) {
        tag(field, kFixed64);
        unsigned char raw[8];
        egm_wire::Writer w(raw, sizeof raw);
        w.fixed_double(value);
        bytes_.insert(bytes_.end(), raw, raw + 8);
    }
    void message_field(std::uint32_t field, const Message& inner) {
        tag(field, kLengthDelimited);
        varint(inner.bytes_.size());
        bytes_.insert(bytes_.end(), inner.bytes_.begin(), inner.bytes_.end());
    }
    [[nodiscard]] std::vector<unsigned char> take() { return std::move(bytes_); }

private:
    void tag(std::uint32_t field, egm_wire::WireType wire) { varint(egm_wire::tag(field, wire)); }
    void varint(std::uint64_t value) {
        unsigned char raw[10];
        egm_wire::Writer w(raw, sizeof raw);
        w.varint(value);
        bytes_.insert(bytes_.end(), raw, raw + w.offset());
    }
    std::vector<unsigned char> bytes_;
};

Message joints_message(const EgmValues& values) {
    Message m;
    for (std::size_t i = 0; i < values.count; ++i) m.double_field(1, values.values[i]);
    return m;
}

Message joint_state(const EgmJointState& s) {
    Message m;
    if (s.has_joints) m.message_field(1, joints_message(s.joints));
    if (s.has_external_joints) m.message_field(3, joints_message(s.external_joints));
    if (s.has_time) {
        Message clock;
        clock.varint_field(1, s.time.sec);
        clock.varint_field(2, s.time.usec);
        m.message_field(4, clock);
    }
    return m;
}

template <typename State>
Message state_message(State state) {
    Message m;
    m.varint_field(1, egm_wire::int32_wire_value(static_cast<std::int32_t>(state)));
    return m;
}

EgmDecodeStatus decode_joint_reference(egm_wire::Reader& reader, EgmJointReference& reference) {
    using namespace egm_wire;
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (wire == kLengthDelimited && field == 1) {
            reference.has_joints = true;
            return read_message(r, [&](Reader& inner) { return decode_double_list_message(inner, reference.joints); });
        }
        if (wire == kLengthDelimited && field == 3) {
            reference.has_external_joints = true;
            return read_message(
                r, [&](Reader& inner) { return decode_double_list_message(inner, reference.external_joints); });
        }
        return r.skip(field, wire);  // 2: Cartesian (EgmPose / EgmCartesianSpeed), not used in joint mode
    });
}

}  // namespace

std::vector<unsigned char> encode_egm_robot(const EgmRobot& robot) {
    Message m;
    if (robot.has_header) {
        Message h;
        if (robot.header.has_seqno) h.varint_field(1, robot.header.seqno);
        if (robot.header.has_tm) h.varint_field(2, robot.header.tm);
        if (robot.header.has_mtype) {
            h.varint_field(3, egm_wire::int32_wire_value(static_cast<std::int32_t>(robot.header.mtype)));
        }
        m.message_field(1, h);
    }
    if (robot.has_feedback) m.message_field(2, joint_state(robot.feedback));
    if (robot.has_planned) m.message_field(3, joint_state(robot.planned));
    if (robot.has_motor_state) m.message_field(4, state_message(robot.motor_state));
    if (robot.has_mci_state) m.message_field(5, state_message(robot.mci_state));
    if (robot.has_mci_convergence_met) m.varint_field(6, robot.mci_convergence_met ? 1 : 0);
    if (robot.has_rapid_exec_state) m.message_field(8, state_message(robot.rapid_exec_state));
    if (robot.has_utilization_rate) m.double_field(10, robot.utilization_rate);
    return m.take();
}

EgmDecodeStatus decode_egm_sensor(const unsigned char* data, std::size_t size, EgmSensor& out) {
    using namespace egm_wire;
    out = EgmSensor{};
    Reader reader(data, data == nullptr ? 0 : size);
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (wire == kLengthDelimited) {
            switch (field) {
                case 1:
                    out.has_header = true;
                    return read_message(r, [&](Reader& inner) { return decode_header(inner, out.header); });
                case 2:
                    out.has_planned = true;
                    return read_message(r, [&](Reader& inner) { return decode_joint_reference(inner, out.planned); });
                case 3:
                    out.has_speed_ref = true;
                    return read_message(r, [&](Reader& inner) { return decode_joint_reference(inner, out.speed_ref); });
                default: break;  // 4: RAPIDtoRobot, not used by the simulated controller
            }
        }
        return r.skip(field, wire);
    });
}

}  // namespace parry::sim
