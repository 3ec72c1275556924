// The EGM wire codec of include/parry/egm_codec.hpp: the wire primitives the simulated robot
// shares, decoding EgmRobot, encoding EgmSensor.
#include "parry/egm_codec.hpp"

namespace parry {

const char* egm_decode_status_name(EgmDecodeStatus status) {
    switch (status) {
        case EgmDecodeStatus::kOk: return "ok";
        case EgmDecodeStatus::kTruncated: return "truncated";
        case EgmDecodeStatus::kMalformedVarint: return "malformed varint";
        case EgmDecodeStatus::kInvalidTag: return "invalid tag";
        case EgmDecodeStatus::kUnexpectedEndGroup: return "unexpected end group";
        case EgmDecodeStatus::kNestingTooDeep: return "groups nested too deep";
        case EgmDecodeStatus::kBadPackedLength: return "packed doubles length not a multiple of 8";
        case EgmDecodeStatus::kTooManyValues: return "too many values in a repeated field";
        case EgmDecodeStatus::kMissingRequiredField: return "missing required field";
        case EgmDecodeStatus::kMixedForceLayout: return "force given in both EgmMeasuredForce layouts";
    }
    return "unknown decode status";
}

const char* egm_encode_status_name(EgmEncodeStatus status) {
    switch (status) {
        case EgmEncodeStatus::kOk: return "ok";
        case EgmEncodeStatus::kBufferTooSmall: return "buffer too small";
        case EgmEncodeStatus::kTooManyValues: return "too many values in a repeated field";
    }
    return "unknown encode status";
}

namespace egm_wire {

EgmDecodeStatus Reader::skip(std::uint32_t field_number, std::uint32_t wire_type) {
    if (wire_type == kEndGroup) return EgmDecodeStatus::kUnexpectedEndGroup;
    if (wire_type != kStartGroup) return skip_scalar(wire_type);
    std::uint32_t open_groups[kEgmMaxGroupDepth] = {};
    int depth = 0;
    open_groups[depth++] = field_number;
    while (depth > 0) {
        if (at_end()) return EgmDecodeStatus::kTruncated;
        std::uint32_t inner_field = 0;
        std::uint32_t inner_wire = 0;
        if (const auto status = read_tag(inner_field, inner_wire); status != EgmDecodeStatus::kOk) return status;
        if (inner_wire == kEndGroup) {
            if (inner_field != open_groups[depth - 1]) return EgmDecodeStatus::kUnexpectedEndGroup;
            --depth;
        } else if (inner_wire == kStartGroup) {
            if (depth == kEgmMaxGroupDepth) return EgmDecodeStatus::kNestingTooDeep;
            open_groups[depth++] = inner_field;
        } else if (const auto status = skip_scalar(inner_wire); status != EgmDecodeStatus::kOk) {
            return status;
        }
    }
    return EgmDecodeStatus::kOk;
}

EgmDecodeStatus Reader::skip_scalar(std::uint32_t wire_type) {
    switch (wire_type) {
        case kVarint: {
            std::uint64_t ignored = 0;
            return read_varint(ignored);
        }
        case kFixed64: return skip_bytes(8);
        case kLengthDelimited: {
            Reader ignored(nullptr, 0);
            return read_length_delimited(ignored);
        }
        case kFixed32: return skip_bytes(4);
        default: return EgmDecodeStatus::kInvalidTag;  // read_tag lets no other value through
    }
}

EgmDecodeStatus Reader::skip_bytes(std::size_t count) {
    if (remaining() < count) return EgmDecodeStatus::kTruncated;
    offset_ += count;
    return EgmDecodeStatus::kOk;
}

namespace {

bool is_repeated_double(std::uint32_t wire_type) { return wire_type == kFixed64 || wire_type == kLengthDelimited; }

// Which required fields were seen, summed over every occurrence of a merged sub-message.
struct RequiredSeen {
    bool feedback_clock_sec = false;
    bool feedback_clock_usec = false;
    bool planned_clock_sec = false;
    bool planned_clock_usec = false;
    bool motor_state = false;
    bool mci_state = false;
    bool rapid_exec_state = false;
};

EgmDecodeStatus decode_clock(Reader& reader, EgmClock& clock, bool& sec_seen, bool& usec_seen) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && wire == kVarint) {
            sec_seen = true;
            return read_varint_as(r, clock.sec);
        }
        if (field == 2 && wire == kVarint) {
            usec_seen = true;
            return read_varint_as(r, clock.usec);
        }
        return r.skip(field, wire);
    });
}

// EgmFeedBack / EgmPlanned (robot side).
EgmDecodeStatus decode_joint_state(Reader& reader, EgmJointState& state, bool& sec_seen, bool& usec_seen) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (wire == kLengthDelimited) {
            switch (field) {
                case 1:
                    state.has_joints = true;
                    return read_message(r,
                                        [&](Reader& inner) { return decode_double_list_message(inner, state.joints); });
                case 3:
                    state.has_external_joints = true;
                    return read_message(
                        r, [&](Reader& inner) { return decode_double_list_message(inner, state.external_joints); });
                case 4:
                    state.has_time = true;
                    return read_message(
                        r, [&](Reader& inner) { return decode_clock(inner, state.time, sec_seen, usec_seen); });
                default: break;  // 2 = EgmPose, 5 = EgmTimestamp: not read by parryd
            }
        }
        return r.skip(field, wire);
    });
}

// EgmMotorState / EgmMCIState / EgmRapidCtrlExecState: `required Enum state = 1;`.
template <typename State>
[[nodiscard]] EgmDecodeStatus decode_state_message(Reader& reader, State& state, bool& seen) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && wire == kVarint) {
            seen = true;
            return read_varint_as(r, state);
        }
        return r.skip(field, wire);
    });
}

EgmDecodeStatus decode_measured_force(Reader& reader, EgmMeasuredForce& force) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && wire == kVarint) {  // newer layout: fcActive
            force.has_fc_active = true;
            return read_varint_as(r, force.fc_active);
        }
        if ((field == 1 || field == 2) && is_repeated_double(wire)) {
            const EgmForceLayout layout = field == 1 ? EgmForceLayout::kV1_1 : EgmForceLayout::kNewer;
            if (force.layout != EgmForceLayout::kNone && force.layout != layout) {
                return EgmDecodeStatus::kMixedForceLayout;
            }
            force.layout = layout;
            return read_repeated_double(r, wire, force.force);
        }
        return r.skip(field, wire);
    });
}

EgmDecodeStatus decode_collision_info(Reader& reader, EgmCollisionInfo& info) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && wire == kVarint) {
            info.has_collision_triggered = true;
            return read_varint_as(r, info.collision_triggered);
        }
        if (field == 2 && is_repeated_double(wire)) return read_repeated_double(r, wire, info.coll_det_quota);
        return r.skip(field, wire);
    });
}

EgmDecodeStatus decode_rapid_data(Reader& reader, EgmRapidData& data) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && wire == kVarint) {
            data.has_dig_val = true;
            return read_varint_as(r, data.dig_val);
        }
        if (field == 2 && is_repeated_double(wire)) return read_repeated_double(r, wire, data.dnum);
        return r.skip(field, wire);
    });
}

constexpr std::size_t varint_size(std::uint64_t value) {
    std::size_t size = 1;
    while (value >= 0x80) {
        value >>= 7;
        ++size;
    }
    return size;
}

// Tags of fields 1..15 are one byte; the EgmSensor schema has no other.
constexpr std::size_t kTagSize = 1;
constexpr std::size_t kDoubleFieldSize = kTagSize + 8;

constexpr std::size_t sub_message_size(std::size_t payload) { return kTagSize + varint_size(payload) + payload; }

constexpr std::size_t header_payload_size(const EgmHeader& header) {
    std::size_t size = 0;
    if (header.has_seqno) size += kTagSize + varint_size(header.seqno);
    if (header.has_tm) size += kTagSize + varint_size(header.tm);
    if (header.has_mtype) size += kTagSize + varint_size(int32_wire_value(static_cast<std::int32_t>(header.mtype)));
    return size;
}

constexpr std::size_t joint_reference_payload_size(const EgmJointReference& reference) {
    std::size_t size = 0;
    if (reference.has_joints) size += sub_message_size(reference.joints.count * kDoubleFieldSize);
    if (reference.has_external_joints) size += sub_message_size(reference.external_joints.count * kDoubleFieldSize);
    return size;
}

inline void write_joints_message(Writer& writer, std::uint32_t field_number, const EgmValues& values) {
    writer.tag(field_number, kLengthDelimited);
    writer.varint(values.count * kDoubleFieldSize);
    for (std::size_t i = 0; i < values.count; ++i) {
        writer.tag(1, kFixed64);  // unpacked: one tag per element, as libprotobuf writes proto2
        writer.fixed_double(values.values[i]);
    }
}

void write_joint_reference(Writer& writer, std::uint32_t field_number, const EgmJointReference& reference) {
    writer.tag(field_number, kLengthDelimited);
    writer.varint(joint_reference_payload_size(reference));
    if (reference.has_joints) write_joints_message(writer, 1, reference.joints);
    if (reference.has_external_joints) write_joints_message(writer, 3, reference.external_joints);
}

constexpr bool counts_fit(const EgmJointReference& reference) {
    return reference.joints.count <= EgmValues::kCapacity && reference.external_joints.count <= EgmValues::kCapacity;
}

}  // namespace

// EgmJoints / EgmTestSignals / the RW7 torqueRef: `repeated double x = 1;`.
EgmDecodeStatus decode_double_list_message(Reader& reader, EgmValues& values) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && is_repeated_double(wire)) return read_repeated_double(r, wire, values);
        return r.skip(field, wire);
    });
}

EgmDecodeStatus decode_header(Reader& reader, EgmHeader& header) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (wire == kVarint) {
            switch (field) {
                case 1: header.has_seqno = true; return read_varint_as(r, header.seqno);
                case 2: header.has_tm = true; return read_varint_as(r, header.tm);
                case 3: header.has_mtype = true; return read_varint_as(r, header.mtype);
                default: break;
            }
        }
        return r.skip(field, wire);
    });
}

}  // namespace egm_wire

EgmDecodeStatus decode_egm_robot(const unsigned char* data, std::size_t size, EgmRobot& out) {
    using namespace egm_wire;
    out = EgmRobot{};
    Reader reader(data, data == nullptr ? 0 : size);
    RequiredSeen seen;
    const EgmDecodeStatus status = for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (wire == kLengthDelimited) {
            switch (field) {
                case 1:
                    out.has_header = true;
                    return read_message(r, [&](Reader& inner) { return decode_header(inner, out.header); });
                case 2:
                    out.has_feedback = true;
                    return read_message(r, [&](Reader& inner) {
                        return decode_joint_state(inner, out.feedback, seen.feedback_clock_sec,
                                                  seen.feedback_clock_usec);
                    });
                case 3:
                    out.has_planned = true;
                    return read_message(r, [&](Reader& inner) {
                        return decode_joint_state(inner, out.planned, seen.planned_clock_sec, seen.planned_clock_usec);
                    });
                case 4:
                    out.has_motor_state = true;
                    return read_message(r, [&](Reader& inner) {
                        return decode_state_message(inner, out.motor_state, seen.motor_state);
                    });
                case 5:
                    out.has_mci_state = true;
                    return read_message(
                        r, [&](Reader& inner) { return decode_state_message(inner, out.mci_state, seen.mci_state); });
                case 7:
                    out.has_test_signals = true;
                    return read_message(
                        r, [&](Reader& inner) { return decode_double_list_message(inner, out.test_signals); });
                case 8:
                    out.has_rapid_exec_state = true;
                    return read_message(r, [&](Reader& inner) {
                        return decode_state_message(inner, out.rapid_exec_state, seen.rapid_exec_state);
                    });
                case 9:
                    out.has_measured_force = true;
                    return read_message(
                        r, [&](Reader& inner) { return decode_measured_force(inner, out.measured_force); });
                case 12:
                    out.has_collision_info = true;
                    return read_message(
                        r, [&](Reader& inner) { return decode_collision_info(inner, out.collision_info); });
                case 13:
                    out.has_rapid_from_robot = true;
                    return read_message(r,
                                        [&](Reader& inner) { return decode_rapid_data(inner, out.rapid_from_robot); });
                case 14:
                    out.has_torque_ref = true;
                    return read_message(
                        r, [&](Reader& inner) { return decode_double_list_message(inner, out.torque_ref); });
                default: break;
            }
        } else if (wire == kVarint && field == 6) {
            out.has_mci_convergence_met = true;
            return read_varint_as(r, out.mci_convergence_met);
        } else if (wire == kVarint && field == 11) {
            out.has_move_index = true;
            return read_varint_as(r, out.move_index);
        } else if (wire == kFixed64 && field == 10) {
            out.has_utilization_rate = true;
            return r.read_double(out.utilization_rate);
        }
        return r.skip(field, wire);
    });
    if (status != EgmDecodeStatus::kOk) return status;

    const bool required_present = (!out.feedback.has_time || (seen.feedback_clock_sec && seen.feedback_clock_usec)) &&
                                  (!out.planned.has_time || (seen.planned_clock_sec && seen.planned_clock_usec)) &&
                                  (!out.has_motor_state || seen.motor_state) &&
                                  (!out.has_mci_state || seen.mci_state) &&
                                  (!out.has_rapid_exec_state || seen.rapid_exec_state);
    return required_present ? EgmDecodeStatus::kOk : EgmDecodeStatus::kMissingRequiredField;
}

EgmEncodeStatus encode_egm_sensor(const EgmSensor& in, unsigned char* buffer, std::size_t capacity,
                                  std::size_t& written) {
    using namespace egm_wire;
    written = 0;
    if (!counts_fit(in.planned) || !counts_fit(in.speed_ref)) return EgmEncodeStatus::kTooManyValues;
    const std::size_t size = egm_sensor_encoded_size(in);
    if (size > capacity || (buffer == nullptr && size > 0)) return EgmEncodeStatus::kBufferTooSmall;

    Writer writer(buffer, capacity);
    if (in.has_header) {
        writer.tag(1, kLengthDelimited);
        writer.varint(header_payload_size(in.header));
        if (in.header.has_seqno) {
            writer.tag(1, kVarint);
            writer.varint(in.header.seqno);
        }
        if (in.header.has_tm) {
            writer.tag(2, kVarint);
            writer.varint(in.header.tm);
        }
        if (in.header.has_mtype) {
            writer.tag(3, kVarint);
            writer.varint(int32_wire_value(static_cast<std::int32_t>(in.header.mtype)));
        }
    }
    if (in.has_planned) write_joint_reference(writer, 2, in.planned);
    if (in.has_speed_ref) write_joint_reference(writer, 3, in.speed_ref);
    written = writer.offset();
    return EgmEncodeStatus::kOk;
}

std::size_t egm_sensor_encoded_size(const EgmSensor& in) {
    using namespace egm_wire;
    std::size_t size = 0;
    if (in.has_header) size += sub_message_size(header_payload_size(in.header));
    if (in.has_planned) size += sub_message_size(joint_reference_payload_size(in.planned));
    if (in.has_speed_ref) size += sub_message_size(joint_reference_payload_size(in.speed_ref));
    return size;
}

}  // namespace parry
