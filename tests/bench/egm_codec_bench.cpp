// The EGM codec's share of the 4 ms cycle: decoding a typical EgmRobot (what an RW 6.10
// controller sends: header, feedback and planned with 6 joints, poses and clocks, states,
// 6 forces, utilization) and encoding the EgmSensor reply (header, 6 joint positions, 6 speeds).
// The EgmRobot bytes are written out by hand here so the benchmark needs no libprotobuf.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "parry/egm_codec.hpp"

namespace {

using Bytes = std::vector<unsigned char>;

void put_varint(Bytes& out, std::uint64_t value) {
    while (value >= 0x80) {
        out.push_back(static_cast<unsigned char>(value | 0x80));
        value >>= 7;
    }
    out.push_back(static_cast<unsigned char>(value));
}
void put_tag(Bytes& out, std::uint32_t field, std::uint32_t wire) {
    put_varint(out, (std::uint64_t{field} << 3) | wire);
}
void put_double(Bytes& out, std::uint32_t field, double value) {
    put_tag(out, field, 1);
    std::uint64_t bits = 0;
    std::memcpy(&bits, &value, sizeof bits);
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<unsigned char>(bits >> (8 * i)));
}
void put_varint_field(Bytes& out, std::uint32_t field, std::uint64_t value) {
    put_tag(out, field, 0);
    put_varint(out, value);
}
void put_message(Bytes& out, std::uint32_t field, const Bytes& payload) {
    put_tag(out, field, 2);
    put_varint(out, payload.size());
    out.insert(out.end(), payload.begin(), payload.end());
}

Bytes joint_state(double base) {
    Bytes joints;
    for (int i = 0; i < 6; ++i) put_double(joints, 1, base + 11.5 * i);
    Bytes pos, orient, euler, pose;
    for (std::uint32_t f = 1; f <= 3; ++f) put_double(pos, f, 400.0 + f);
    for (std::uint32_t f = 1; f <= 4; ++f) put_double(orient, f, 0.5);
    for (std::uint32_t f = 1; f <= 3; ++f) put_double(euler, f, 30.0 * f);
    put_message(pose, 1, pos);
    put_message(pose, 2, orient);
    put_message(pose, 3, euler);
    Bytes clock;
    put_varint_field(clock, 1, 28397);
    put_varint_field(clock, 2, 221000);
    Bytes state;
    put_message(state, 1, joints);
    put_message(state, 2, pose);
    put_message(state, 4, clock);
    return state;
}

Bytes typical_robot() {
    Bytes header, state, out, force;
    put_varint_field(header, 1, 352216);
    put_varint_field(header, 2, 28397221);
    put_varint_field(header, 3, 2);
    put_message(out, 1, header);
    put_message(out, 2, joint_state(-40.0));
    put_message(out, 3, joint_state(-39.5));
    for (std::uint32_t f : {4u, 5u, 8u}) {
        Bytes s;
        put_varint_field(s, 1, f == 5 ? 3 : 1);
        put_message(out, f, s);
    }
    put_varint_field(out, 6, 0);
    for (int i = 0; i < 6; ++i) put_double(force, 1, 0.1 * i);
    put_message(out, 9, force);
    put_double(out, 10, 42.0);
    return out;
}

void BM_DecodeTypicalEgmRobot(benchmark::State& state) {
    const Bytes bytes = typical_robot();
    parry::EgmRobot robot;
    for (auto _ : state) {
        benchmark::DoNotOptimize(bytes.data());
        const auto status = parry::decode_egm_robot(bytes.data(), bytes.size(), robot);
        benchmark::DoNotOptimize(status);
        benchmark::DoNotOptimize(robot);
    }
    state.counters["bytes"] = static_cast<double>(bytes.size());
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
BENCHMARK(BM_DecodeTypicalEgmRobot);

void BM_EncodeEgmSensor(benchmark::State& state) {
    parry::EgmSensor sensor;
    sensor.has_header = true;
    sensor.header.has_seqno = true;
    sensor.header.seqno = 1234;
    sensor.header.has_tm = true;
    sensor.header.has_mtype = true;
    sensor.header.mtype = parry::EgmMessageType::kCorrection;
    sensor.has_planned = true;
    sensor.planned.has_joints = true;
    sensor.has_speed_ref = true;
    sensor.speed_ref.has_joints = true;
    for (int i = 0; i < 6; ++i) {
        (void)sensor.planned.joints.push(10.0 * i - 25.0);
        (void)sensor.speed_ref.joints.push(1.5 * i);
    }
    unsigned char buffer[512];
    std::size_t written = 0;
    for (auto _ : state) {
        ++sensor.header.seqno;  // a new reply each cycle, as parryd sends
        benchmark::DoNotOptimize(sensor);
        const auto status = parry::encode_egm_sensor(sensor, buffer, sizeof buffer, written);
        benchmark::DoNotOptimize(status);
        benchmark::DoNotOptimize(buffer);
    }
    state.counters["bytes"] = static_cast<double>(written);
}
BENCHMARK(BM_EncodeEgmSensor);

}  // namespace

BENCHMARK_MAIN();
