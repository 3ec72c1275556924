// The firmware's side of the EGM wire codec (include/parry/egm_codec.hpp): decoding EgmRobot,
// encoding EgmSensor.
#include "parry/egm_codec.hpp"

namespace parry {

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

}  // namespace parry
