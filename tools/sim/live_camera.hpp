#pragma once
// The simulated stereo camera running live next to parry-sim's real-time loop: its own thread
// renders a frame at the [camera] rate (StereoCamera, analytic) of where the simulated balls are
// at that moment (every ball of a volley: up to kMaxBalls) — extrapolated ballistically from the newest state the loop
// published — and publishes it into the camera shared memory parryd reads, stamped with its capture time on
// CLOCK_MONOTONIC (steady_clock), the clock of a V4L2 timestamp. Rendering stays off the 4 ms
// EGM cycle, which only hands over the ball's state (under a mutex, a few doubles).
#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>

#include "parry/cell_config.hpp"
#include "sim/ball_flight.hpp"
#include "sim/camera_shm_writer.hpp"
#include "sim/sim_model.hpp"
#include "sim/stereo_camera.hpp"

namespace parry::sim {

class LiveCamera {
public:
    // Creates the camera and its shared memory ([camera] shm_name). nullptr with `error` set.
    static std::unique_ptr<LiveCamera> start(const CellConfig& cell, std::uint64_t seed, std::string& error);
    ~LiveCamera();
    LiveCamera(const LiveCamera&) = delete;
    LiveCamera& operator=(const LiveCamera&) = delete;

    // The balls' world states now (called by the loop after every cycle; at most kMaxBalls).
    void update(std::span<const BallState> balls);
    [[nodiscard]] std::uint64_t frames() const { return frames_.load(); }

private:
    LiveCamera() = default;
    void loop();

    std::unique_ptr<StereoCamera> camera_;
    std::unique_ptr<CameraShmWriter> writer_;
    double capture_latency_ = 0.0;
    std::mutex mutex_;
    std::array<BallState, kMaxBalls> balls_{};
    std::size_t ball_count_ = 0;
    double state_time_ = -1.0;  // steady_clock s of the newest state; < 0: none yet
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> frames_{0};
    std::thread thread_;
};

}  // namespace parry::sim
