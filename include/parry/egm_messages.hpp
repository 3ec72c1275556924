#pragma once
// The parts of ABB's EGM messages (egm.proto, package abb.egm, proto2) that parryd reads and
// writes, as plain fixed-capacity structs: no allocation, no exceptions, so the firmware can
// decode and encode them without the protobuf runtime (codec: parry/egm_codec.hpp).
//
// Units are those ON THE WIRE (V1.1, RobotWare >= 6.07): joints in degrees, joint speeds in
// deg/s, linear external axes in mm, times in ms / s+us. Nothing in these structs is SI. The
// conversion to radians happens at this boundary only, with the helpers at the end of this file,
// so no degree value ever travels further into the firmware.
// V1.0 controllers (RobotWare 6.0-6.06) sent joint values in radians and no feedBack.time; the
// codec passes such values through untouched (a V1.0 message simply has feedback.has_time false).
//
// Every optional field has a `has_` flag, set by the decoder when the field was on the wire and
// read by the encoder to decide whether to emit it. Repeated fields hold their count.
#include <cstddef>
#include <cstdint>
#include <numbers>

#include "parry/joints.hpp"

namespace parry {

// ABB's manual (3HAC073318 §3.1.3): a repeated field holds at most 6 values, except the RAPID
// data arrays, which hold at most 40. Anything longer is rejected, never truncated.
inline constexpr std::size_t kEgmMaxRepeatedValues = 6;
inline constexpr std::size_t kEgmMaxRapidValues = 40;

template <std::size_t Capacity>
struct EgmDoubleList {
    static constexpr std::size_t kCapacity = Capacity;
    double values[Capacity] = {};
    std::size_t count = 0;

    [[nodiscard]] bool full() const { return count >= Capacity; }
    // Returns false (and keeps the list unchanged) when the list is full.
    [[nodiscard]] bool push(double value) {
        if (count >= Capacity) return false;
        values[count++] = value;
        return true;
    }
};

// Joint positions (deg, mm for linear external axes), speeds (deg/s), forces, signals: all ≤ 6.
using EgmValues = EgmDoubleList<kEgmMaxRepeatedValues>;
using EgmRapidValues = EgmDoubleList<kEgmMaxRapidValues>;

// proto2 enums. Values outside the listed ones are kept as they arrived (the underlying type
// holds any int32), so a newer controller's states are visible rather than silently dropped;
// compare against the enumerators before acting on them.
enum class EgmMessageType : std::int32_t {
    kUndefined = 0,
    kCommand = 1,         // reserved by ABB
    kData = 2,            // controller -> sensor (EgmRobot)
    kCorrection = 3,      // sensor -> controller, position guidance (what parryd sends)
    kPathCorrection = 4,  // sensor -> controller, path correction
};
enum class EgmMotorState : std::int32_t { kUndefined = 0, kOn = 1, kOff = 2 };
enum class EgmMciState : std::int32_t { kUndefined = 0, kError = 1, kStopped = 2, kRunning = 3 };
enum class EgmRapidExecState : std::int32_t { kUndefined = 0, kStopped = 1, kRunning = 2 };

struct EgmHeader {
    bool has_seqno = false;
    std::uint32_t seqno = 0;  // sender's counter, +1 per message
    bool has_tm = false;
    std::uint32_t tm = 0;  // ms, the sender's clock
    bool has_mtype = false;
    EgmMessageType mtype = EgmMessageType::kUndefined;
};

struct EgmClock {            // both fields are `required` in the proto
    std::uint64_t sec = 0;   // s; RobotStudio counts from controller start, not 1970
    std::uint64_t usec = 0;  // us
};

// EgmFeedBack and the controller's EgmPlanned share this shape (fields 1, 3, 4; the Cartesian
// pose (2) and the RW7 PTP timestamp (5) are not used by parryd and are skipped on decode).
struct EgmJointState {
    bool has_joints = false;
    EgmValues joints;  // deg (V1.0: rad)
    bool has_external_joints = false;
    EgmValues external_joints;  // deg (rotating) or mm (linear)
    bool has_time = false;      // V1.1 and later
    EgmClock time;
};

// EgmMeasuredForce changed numbering between versions (wire-incompatible):
//   V1.1 / RW 6.10:  repeated double force = 1;
//   newer / RW7:     optional bool fcActive = 1; repeated double force = 2;
// The decoder tells them apart by (field number, wire type) and records which one it saw.
enum class EgmForceLayout : std::uint8_t {
    kNone = 0,   // no force values on the wire
    kV1_1 = 1,   // force was field 1
    kNewer = 2,  // force was field 2
};
struct EgmMeasuredForce {
    bool has_fc_active = false;  // newer layout only
    bool fc_active = false;
    EgmForceLayout layout = EgmForceLayout::kNone;
    EgmValues force;
};

struct EgmCollisionInfo {  // newer versions only
    bool has_collision_triggered = false;
    bool collision_triggered = false;  // proto name: collsionTriggered (sic)
    EgmValues coll_det_quota;
};

struct EgmRapidData {  // EgmRAPIDdata, newer versions only
    bool has_dig_val = false;
    bool dig_val = false;
    EgmRapidValues dnum;
};

// EgmRobot: controller -> sensor, every EGM cycle (4 ms).
struct EgmRobot {
    bool has_header = false;  // 1
    EgmHeader header;
    bool has_feedback = false;  // 2: measured
    EgmJointState feedback;
    bool has_planned = false;  // 3: what the controller commands
    EgmJointState planned;
    bool has_motor_state = false;  // 4
    EgmMotorState motor_state = EgmMotorState::kUndefined;
    bool has_mci_state = false;  // 5
    EgmMciState mci_state = EgmMciState::kUndefined;
    bool has_mci_convergence_met = false;  // 6
    bool mci_convergence_met = false;
    bool has_test_signals = false;  // 7
    EgmValues test_signals;
    bool has_rapid_exec_state = false;  // 8
    EgmRapidExecState rapid_exec_state = EgmRapidExecState::kUndefined;
    bool has_measured_force = false;  // 9 (V1.1)
    EgmMeasuredForce measured_force;
    bool has_utilization_rate = false;  // 10 (RW 6.10): % of the robot's capability needed
    double utilization_rate = 0.0;
    bool has_move_index = false;  // 11 (newer)
    std::uint32_t move_index = 0;
    bool has_collision_info = false;  // 12 (newer)
    EgmCollisionInfo collision_info;
    bool has_rapid_from_robot = false;  // 13 (newer)
    EgmRapidData rapid_from_robot;
    bool has_torque_ref = false;  // 14 (RW7, raw mode only)
    EgmValues torque_ref;
};

// EgmSensor's EgmPlanned (joint mode) and EgmSpeedRef share this shape: field 1 = joints,
// field 3 = externalJoints (field 2, Cartesian, is not used in joint mode and never emitted).
struct EgmJointReference {
    bool has_joints = false;
    EgmValues joints;  // planned: deg; speedRef: deg/s
    bool has_external_joints = false;
    EgmValues external_joints;  // deg / mm (planned), deg/s / mm/s (speedRef)
};

// EgmSensor: sensor -> controller, one per received EgmRobot. header.mtype must be kCorrection.
struct EgmSensor {
    bool has_header = false;  // 1
    EgmHeader header;
    bool has_planned = false;  // 2: the position reference
    EgmJointReference planned;
    bool has_speed_ref = false;  // 3: velocity feed-forward
    EgmJointReference speed_ref;
};

// ---- the unit boundary: wire degrees <-> firmware radians ----

[[nodiscard]] constexpr double degrees_to_radians(double degrees) { return degrees * (std::numbers::pi / 180.0); }
[[nodiscard]] constexpr double radians_to_degrees(double radians) { return radians * (180.0 / std::numbers::pi); }

// Robot joints from the wire (deg) into the firmware's JointVector (rad). False, and `radians`
// untouched, unless the wire carried exactly one value per joint.
[[nodiscard]] bool egm_joints_to_radians(const EgmValues& degrees, JointVector& radians);

// The firmware's JointVector (rad, or rad/s) as the wire's 6 values (deg, or deg/s).
[[nodiscard]] EgmValues egm_joints_to_degrees(const JointVector& radians);

}  // namespace parry
