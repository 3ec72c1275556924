#pragma once
// The robot controller's half of the EGM wire codec, which the firmware never needs: encoding
// EgmRobot and decoding EgmSensor. Built on the firmware codec's own wire primitives
// (parry/egm_codec.hpp, egm_wire::Reader/Writer and its field decoders), so both directions share
// one reading of proto2; the unit test checks each against the firmware's opposite half.
//
// encode_egm_robot emits what libprotobuf would for the fields the simulated controller fills:
// header, feedBack and planned (joints, externalJoints, time), motorState, mciState,
// mciConvergenceMet, rapidExecState, utilizationRate — fields in number order, repeated doubles
// unpacked. Other EgmRobot fields are not emitted.
#include <cstddef>
#include <vector>

#include "parry/egm_codec.hpp"

namespace parry::sim {

[[nodiscard]] std::vector<unsigned char> encode_egm_robot(const EgmRobot& robot);

[[nodiscard]] EgmDecodeStatus decode_egm_sensor(const unsigned char* data, std::size_t size, EgmSensor& out);

}  // namespace parry::sim
