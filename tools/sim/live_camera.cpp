#include "sim/live_camera.hpp"

#include <algorithm>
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

void LiveCamera::update(std::span<const BallState> balls) {
    const std::lock_guard<std::mutex> lock(mutex_);
    ball_count_ = std::min(balls.size(), balls_.size());
    std::copy_n(balls.begin(), ball_count_, balls_.begin());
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
        std::array<BallState, kMaxBalls> balls;
        std::size_t count = 0;
        double t0 = 0.0;
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            balls = balls_;
            count = ball_count_;
            t0 = state_time_;
        }
        if (t0 < 0.0) continue;
        // Over the few ms between the loop's newest state and the exposure, drag is negligible.
        std::array<BallPath, kMaxBalls> paths;
        for (std::size_t b = 0; b < count; ++b) {
            paths[b] = [&, b](double t) -> std::optional<Eigen::Vector3d> {
                const double dt = t - t0;
                return balls[b].position + balls[b].velocity * dt + 0.5 * gravity * dt * dt;
            };
        }
        (void)camera_->render_to(*writer_, std::span<const BallPath>(paths.data(), count), capture);
        ++frames_;
    }
}

}  // namespace parry::sim
