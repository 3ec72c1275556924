#pragma once
// EGM's protobuf wire format (proto2), decoded and encoded by hand over the fixed-capacity
// structs of parry/egm_messages.hpp. Firmware-grade: no allocation, no exceptions, no I/O; every
// error is a status value. The firmware never links libprotobuf; tests/unit/egm_codec_test.cpp
// checks this codec against it byte for byte.
//
// Decoding rules (what a datagram from any RobotWare version may contain):
// - Fields are matched by (field number, wire type), never by field number alone: that is how the
//   two incompatible EgmMeasuredForce layouts are told apart, and how a future type change of a
//   field stays harmless.
// - A known field number arriving with an unexpected wire type is SKIPPED like an unknown field,
//   exactly as libprotobuf does (it files it under unknown fields). It is not an error.
// - Unknown fields of every wire type are skipped: varint, 64-bit, length-delimited, 32-bit, and
//   groups (start/end group, matched by field number, nested at most kEgmMaxGroupDepth deep).
//   Known sub-messages parryd does not read (EgmPose, EgmTimestamp) are skipped as whole LEN
//   fields, so their own required fields are not checked.
// - Repeated doubles are accepted unpacked (what ABB sends) and packed (what a proto3-minded peer
//   might send); both may be mixed. More values than the struct holds is kTooManyValues: the
//   list is never truncated and the buffer never overrun. (libprotobuf would accept them; ABB's
//   manual caps every repeated field at 6, RAPID data at 40.)
// - Every length is checked against the bytes left in its enclosing message, so nesting is
//   bounded by the schema (at most EgmRobot > EgmFeedBack > EgmJoints/EgmClock) plus the group
//   limit; nothing recurses on attacker-controlled depth.
// - Scalars repeated on the wire: the last one wins; sub-messages repeated on the wire merge
//   (repeated fields inside them append), as proto2 specifies. Required fields (EgmClock.sec/usec,
//   the state of EgmMotorState/EgmMCIState/EgmRapidCtrlExecState) are checked after merging.
// - uint32 fields take the low 32 bits of their varint, bools are "varint != 0", enums keep any
//   int32 value (see egm_messages.hpp), like libprotobuf except that libprotobuf moves unknown
//   proto2 enum values into unknown fields.
//
// Encoding emits exactly what libprotobuf's SerializeToString emits for proto2: fields in field
// number order, optional fields only when their has_ flag is set (an empty sub-message still
// emits its tag and a zero length), repeated doubles unpacked, lengths as minimal varints.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "parry/egm_messages.hpp"

namespace parry {

enum class EgmDecodeStatus : std::uint8_t {
    kOk = 0,
    kTruncated,             // a varint, value, length or group runs past the end of its message
    kMalformedVarint,       // a varint longer than 10 bytes, or overflowing 64 bits
    kInvalidTag,            // field number 0 or beyond 2^29 - 1, or wire type 6 or 7
    kUnexpectedEndGroup,    // an end-group tag with no group open, or closing another field's group
    kNestingTooDeep,        // unknown groups nested deeper than kEgmMaxGroupDepth
    kBadPackedLength,       // a packed repeated double whose length is not a multiple of 8
    kTooManyValues,         // a repeated field longer than its capacity (6; RAPID data 40)
    kMissingRequiredField,  // e.g. an EgmClock without usec, an EgmMotorState without state
    kMixedForceLayout,      // EgmMeasuredForce carrying force as field 1 (V1.1) AND field 2 (newer)
};

enum class EgmEncodeStatus : std::uint8_t {
    kOk = 0,
    kBufferTooSmall,  // nothing was written; the message needs more than `capacity` bytes
    kTooManyValues,   // a list's count exceeds its capacity: the struct is corrupt
};

[[nodiscard]] constexpr const char* egm_decode_status_name(EgmDecodeStatus status) {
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

[[nodiscard]] constexpr const char* egm_encode_status_name(EgmEncodeStatus status) {
    switch (status) {
        case EgmEncodeStatus::kOk: return "ok";
        case EgmEncodeStatus::kBufferTooSmall: return "buffer too small";
        case EgmEncodeStatus::kTooManyValues: return "too many values in a repeated field";
    }
    return "unknown encode status";
}

// Unknown groups are legal proto2 but never sent by ABB; a small fixed bound keeps skipping them
// iterative with a stack of this many field numbers.
inline constexpr int kEgmMaxGroupDepth = 8;

namespace egm_wire {

enum WireType : std::uint32_t {
    kVarint = 0,
    kFixed64 = 1,
    kLengthDelimited = 2,
    kStartGroup = 3,
    kEndGroup = 4,
    kFixed32 = 5,
};

[[nodiscard]] constexpr std::uint32_t tag(std::uint32_t field_number, WireType wire_type) {
    return (field_number << 3) | wire_type;
}

inline constexpr std::uint32_t kMaxFieldNumber = (1u << 29) - 1;

// A bounds-checked cursor over one message's bytes. Works on offsets, never on pointers past
// the end, so no arithmetic can leave the buffer.
class Reader {
public:
    Reader(const unsigned char* data, std::size_t size) : data_(data), size_(size) {}

    [[nodiscard]] bool at_end() const { return offset_ >= size_; }
    [[nodiscard]] std::size_t remaining() const { return size_ - offset_; }

    [[nodiscard]] EgmDecodeStatus read_varint(std::uint64_t& value) {
        value = 0;
        for (int i = 0; i < 10; ++i) {
            if (offset_ >= size_) return EgmDecodeStatus::kTruncated;
            const std::uint64_t byte = data_[offset_++];
            // The 10th byte may only carry bit 63.
            if (i == 9 && byte > 1) return EgmDecodeStatus::kMalformedVarint;
            value |= (byte & 0x7f) << (7 * i);
            if ((byte & 0x80) == 0) return EgmDecodeStatus::kOk;
        }
        return EgmDecodeStatus::kMalformedVarint;
    }

    [[nodiscard]] EgmDecodeStatus read_tag(std::uint32_t& field_number, std::uint32_t& wire_type) {
        std::uint64_t raw = 0;
        if (const auto status = read_varint(raw); status != EgmDecodeStatus::kOk) return status;
        if (raw > 0xffffffffu) return EgmDecodeStatus::kInvalidTag;
        field_number = static_cast<std::uint32_t>(raw >> 3);
        wire_type = static_cast<std::uint32_t>(raw & 7);
        if (field_number == 0 || wire_type > kFixed32) return EgmDecodeStatus::kInvalidTag;
        return EgmDecodeStatus::kOk;
    }

    [[nodiscard]] EgmDecodeStatus read_fixed64(std::uint64_t& value) {
        if (remaining() < 8) return EgmDecodeStatus::kTruncated;
        value = 0;
        for (int i = 0; i < 8; ++i) value |= std::uint64_t{data_[offset_ + i]} << (8 * i);
        offset_ += 8;
        return EgmDecodeStatus::kOk;
    }

    [[nodiscard]] EgmDecodeStatus read_double(double& value) {
        std::uint64_t bits = 0;
        if (const auto status = read_fixed64(bits); status != EgmDecodeStatus::kOk) return status;
        value = std::bit_cast<double>(bits);
        return EgmDecodeStatus::kOk;
    }

    // Reads a length prefix and hands out the following `length` bytes as their own reader.
    [[nodiscard]] EgmDecodeStatus read_length_delimited(Reader& inner) {
        std::uint64_t length = 0;
        if (const auto status = read_varint(length); status != EgmDecodeStatus::kOk) return status;
        if (length > remaining()) return EgmDecodeStatus::kTruncated;
        inner = Reader(data_ + offset_, static_cast<std::size_t>(length));
        offset_ += static_cast<std::size_t>(length);
        return EgmDecodeStatus::kOk;
    }

    // Skips the value of a field whose tag was just read. Groups are skipped up to their
    // matching end tag, however their content is laid out.
    [[nodiscard]] EgmDecodeStatus skip(std::uint32_t field_number, std::uint32_t wire_type) {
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

private:
    [[nodiscard]] EgmDecodeStatus skip_scalar(std::uint32_t wire_type) {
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
    [[nodiscard]] EgmDecodeStatus skip_bytes(std::size_t count) {
        if (remaining() < count) return EgmDecodeStatus::kTruncated;
        offset_ += count;
        return EgmDecodeStatus::kOk;
    }

    const unsigned char* data_;
    std::size_t size_;
    std::size_t offset_ = 0;
};

// Runs `on_field(field_number, wire_type, reader)` for every field of the message in `reader`;
// the handler consumes the value (or calls reader.skip) and returns a status.
template <typename OnField>
[[nodiscard]] EgmDecodeStatus for_each_field(Reader& reader, OnField&& on_field) {
    while (!reader.at_end()) {
        std::uint32_t field_number = 0;
        std::uint32_t wire_type = 0;
        if (const auto status = reader.read_tag(field_number, wire_type); status != EgmDecodeStatus::kOk) {
            return status;
        }
        if (const auto status = on_field(field_number, wire_type, reader); status != EgmDecodeStatus::kOk) {
            return status;
        }
    }
    return EgmDecodeStatus::kOk;
}

// One element (wire type 1) or a packed run (wire type 2) of a repeated double.
template <std::size_t Capacity>
[[nodiscard]] EgmDecodeStatus read_repeated_double(Reader& reader, std::uint32_t wire_type,
                                                   EgmDoubleList<Capacity>& list) {
    if (wire_type == kFixed64) {
        double value = 0.0;
        if (const auto status = reader.read_double(value); status != EgmDecodeStatus::kOk) return status;
        return list.push(value) ? EgmDecodeStatus::kOk : EgmDecodeStatus::kTooManyValues;
    }
    Reader packed(nullptr, 0);
    if (const auto status = reader.read_length_delimited(packed); status != EgmDecodeStatus::kOk) return status;
    if (packed.remaining() % 8 != 0) return EgmDecodeStatus::kBadPackedLength;
    if (packed.remaining() / 8 > Capacity - list.count) return EgmDecodeStatus::kTooManyValues;
    while (!packed.at_end()) {
        double value = 0.0;
        if (const auto status = packed.read_double(value); status != EgmDecodeStatus::kOk) return status;
        (void)list.push(value);  // room checked above
    }
    return EgmDecodeStatus::kOk;
}

[[nodiscard]] inline bool is_repeated_double(std::uint32_t wire_type) {
    return wire_type == kFixed64 || wire_type == kLengthDelimited;
}

template <typename Value>
[[nodiscard]] EgmDecodeStatus read_varint_as(Reader& reader, Value& value) {
    std::uint64_t raw = 0;
    if (const auto status = reader.read_varint(raw); status != EgmDecodeStatus::kOk) return status;
    if constexpr (std::is_same_v<Value, bool>) {
        value = raw != 0;
    } else if constexpr (std::is_enum_v<Value>) {
        // int32 on the wire: the low 32 bits, as a signed value (negatives come sign-extended).
        value = static_cast<Value>(static_cast<std::int32_t>(static_cast<std::uint32_t>(raw)));
    } else {
        value = static_cast<Value>(raw);  // uint32 / uint64: proto keeps the low bits
    }
    return EgmDecodeStatus::kOk;
}

// Sub-message field: decodes the LEN payload with `decode_inner(reader)`.
template <typename DecodeInner>
[[nodiscard]] EgmDecodeStatus read_message(Reader& reader, DecodeInner&& decode_inner) {
    Reader inner(nullptr, 0);
    if (const auto status = reader.read_length_delimited(inner); status != EgmDecodeStatus::kOk) return status;
    return decode_inner(inner);
}

// EgmJoints / EgmTestSignals / the RW7 torqueRef: `repeated double x = 1;`.
[[nodiscard]] inline EgmDecodeStatus decode_double_list_message(Reader& reader, EgmValues& values) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && is_repeated_double(wire)) return read_repeated_double(r, wire, values);
        return r.skip(field, wire);
    });
}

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

[[nodiscard]] inline EgmDecodeStatus decode_clock(Reader& reader, EgmClock& clock, bool& sec_seen, bool& usec_seen) {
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
[[nodiscard]] inline EgmDecodeStatus decode_joint_state(Reader& reader, EgmJointState& state, bool& sec_seen,
                                                        bool& usec_seen) {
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

[[nodiscard]] inline EgmDecodeStatus decode_measured_force(Reader& reader, EgmMeasuredForce& force) {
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

[[nodiscard]] inline EgmDecodeStatus decode_collision_info(Reader& reader, EgmCollisionInfo& info) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && wire == kVarint) {
            info.has_collision_triggered = true;
            return read_varint_as(r, info.collision_triggered);
        }
        if (field == 2 && is_repeated_double(wire)) return read_repeated_double(r, wire, info.coll_det_quota);
        return r.skip(field, wire);
    });
}

[[nodiscard]] inline EgmDecodeStatus decode_rapid_data(Reader& reader, EgmRapidData& data) {
    return for_each_field(reader, [&](std::uint32_t field, std::uint32_t wire, Reader& r) {
        if (field == 1 && wire == kVarint) {
            data.has_dig_val = true;
            return read_varint_as(r, data.dig_val);
        }
        if (field == 2 && is_repeated_double(wire)) return read_repeated_double(r, wire, data.dnum);
        return r.skip(field, wire);
    });
}

[[nodiscard]] inline EgmDecodeStatus decode_header(Reader& reader, EgmHeader& header) {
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

// Decodes one EgmRobot datagram into `out` (reset first). On any status but kOk, `out` holds
// whatever was decoded before the error and must not be used.
[[nodiscard]] EgmDecodeStatus decode_egm_robot(const unsigned char* data, std::size_t size, EgmRobot& out);

namespace egm_wire {

[[nodiscard]] constexpr std::size_t varint_size(std::uint64_t value) {
    std::size_t size = 1;
    while (value >= 0x80) {
        value >>= 7;
        ++size;
    }
    return size;
}

// int32 (enums) go on the wire sign-extended to 64 bits, so a negative value takes 10 bytes.
[[nodiscard]] constexpr std::uint64_t int32_wire_value(std::int32_t value) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(value));
}

// Tags of fields 1..15 are one byte; the EgmSensor schema has no other.
inline constexpr std::size_t kTagSize = 1;
inline constexpr std::size_t kDoubleFieldSize = kTagSize + 8;

[[nodiscard]] constexpr std::size_t sub_message_size(std::size_t payload) {
    return kTagSize + varint_size(payload) + payload;
}

[[nodiscard]] constexpr std::size_t header_payload_size(const EgmHeader& header) {
    std::size_t size = 0;
    if (header.has_seqno) size += kTagSize + varint_size(header.seqno);
    if (header.has_tm) size += kTagSize + varint_size(header.tm);
    if (header.has_mtype) size += kTagSize + varint_size(int32_wire_value(static_cast<std::int32_t>(header.mtype)));
    return size;
}

[[nodiscard]] constexpr std::size_t joint_reference_payload_size(const EgmJointReference& reference) {
    std::size_t size = 0;
    if (reference.has_joints) size += sub_message_size(reference.joints.count * kDoubleFieldSize);
    if (reference.has_external_joints) size += sub_message_size(reference.external_joints.count * kDoubleFieldSize);
    return size;
}

// Writes into a buffer whose room the caller has already checked; still refuses to overrun it.
class Writer {
public:
    Writer(unsigned char* buffer, std::size_t capacity) : buffer_(buffer), capacity_(capacity) {}

    void byte(std::uint8_t value) {
        if (offset_ < capacity_) buffer_[offset_] = value;
        ++offset_;
    }
    void varint(std::uint64_t value) {
        while (value >= 0x80) {
            byte(static_cast<std::uint8_t>(value | 0x80));
            value >>= 7;
        }
        byte(static_cast<std::uint8_t>(value));
    }
    void tag(std::uint32_t field_number, WireType wire_type) { varint(egm_wire::tag(field_number, wire_type)); }
    void fixed_double(double value) {
        const auto bits = std::bit_cast<std::uint64_t>(value);
        for (int i = 0; i < 8; ++i) byte(static_cast<std::uint8_t>(bits >> (8 * i)));
    }
    [[nodiscard]] std::size_t offset() const { return offset_; }

private:
    unsigned char* buffer_;
    std::size_t capacity_;
    std::size_t offset_ = 0;
};

inline void write_joints_message(Writer& writer, std::uint32_t field_number, const EgmValues& values) {
    writer.tag(field_number, kLengthDelimited);
    writer.varint(values.count * kDoubleFieldSize);
    for (std::size_t i = 0; i < values.count; ++i) {
        writer.tag(1, kFixed64);  // unpacked: one tag per element, as libprotobuf writes proto2
        writer.fixed_double(values.values[i]);
    }
}

inline void write_joint_reference(Writer& writer, std::uint32_t field_number, const EgmJointReference& reference) {
    writer.tag(field_number, kLengthDelimited);
    writer.varint(joint_reference_payload_size(reference));
    if (reference.has_joints) write_joints_message(writer, 1, reference.joints);
    if (reference.has_external_joints) write_joints_message(writer, 3, reference.external_joints);
}

[[nodiscard]] constexpr bool counts_fit(const EgmJointReference& reference) {
    return reference.joints.count <= EgmValues::kCapacity && reference.external_joints.count <= EgmValues::kCapacity;
}

}  // namespace egm_wire

// Bytes encode_egm_sensor will write for `in` (counts assumed within capacity).
[[nodiscard]] constexpr std::size_t egm_sensor_encoded_size(const EgmSensor& in) {
    using namespace egm_wire;
    std::size_t size = 0;
    if (in.has_header) size += sub_message_size(header_payload_size(in.header));
    if (in.has_planned) size += sub_message_size(joint_reference_payload_size(in.planned));
    if (in.has_speed_ref) size += sub_message_size(joint_reference_payload_size(in.speed_ref));
    return size;
}

// Encodes `in` into buffer[0, capacity). On kOk `written` is the message length; otherwise it
// is 0 and the buffer is untouched.
[[nodiscard]] EgmEncodeStatus encode_egm_sensor(const EgmSensor& in, unsigned char* buffer, std::size_t capacity,
                                                std::size_t& written);

}  // namespace parry
