#include "sim/live_camera.hpp"

#include <chrono>

namespace parry::sim {

namespace {
double steady_now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

std::unique_ptr<LiveCamera> LiveCamera::start(const CellConfig& cell, std::uint64_t seed, std::string& error) {
    std::unique_ptr<LiveCamera> live(new LiveCamera);
    live->camera_ = StereoCamera::create(cell, seed, error);
    if (!live->camera_) return nullptr;
    live->writer_ = CameraShmWriter::create(cell.camera.shm_name, 2 * cell.camera.width, cell.camera.height,
                                            PixelFormat::kBgr24, 3, error);
    if (!live->writer_) return nullptr;
    live->capture_latency_ = cell.camera.capture_latency;
    live->thread_ = std::thread([raw = live.get()] { raw->loop(); });
    return live;
}

LiveCamera::~LiveCamera() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
}

void LiveCamera::update(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity) {
    const std::lock_guard<std::mutex> lock(mutex_);
    position_ = position;
    velocity_ = velocity;
    state_time_ = steady_now();
}

void LiveCamera::loop() {
    const double period = camera_->frame_period();
    const auto start = std::chrono::steady_clock::now();
    const double start_s = std::chrono::duration<double>(start.time_since_epoch()).count();
    const Eigen::Vector3d gravity(0.0, 0.0, -9.81);
    for (long k = 0; !stop_; ++k) {
        const double capture = start_s + static_cast<double>(k) * period;
        // The frame exists capture_latency after its exposure, as from a real camera.
        std::this_thread::sleep_until(
            start + std::chrono::duration<double>(static_cast<double>(k) * period + capture_latency_));
        Eigen::Vector3d p, v;
        double t0 = 0.0;
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            p = position_;
            v = velocity_;
            t0 = state_time_;
        }
        if (t0 < 0.0) continue;
        // Over the few ms between the loop's newest state and the exposure, drag is negligible.
        const BallPath ball = [&](double t) -> std::optional<Eigen::Vector3d> {
            const double dt = t - t0;
            return p + v * dt + 0.5 * gravity * dt * dt;
        };
        (void)camera_->render_to(*writer_, {&ball, 1}, capture);
        ++frames_;
    }
}

}  // namespace parry::sim
