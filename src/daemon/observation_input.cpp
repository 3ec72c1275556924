#include "daemon/observation_input.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace parry::daemon {

ObservationInput::ObservationInput(const TableQuery& query, CommitRing& commits, Handoffs& handoffs, double egm_lag)
    : query_(query), commits_(commits), handoffs_(handoffs), egm_lag_(egm_lag) {}

ObservationInput::~ObservationInput() {
    if (fd_ >= 0) ::close(fd_);
}

bool ObservationInput::open(const char* path, char* why, std::size_t why_capacity) {
    struct stat st {};
    if (::stat(path, &st) != 0) {
        std::snprintf(why, why_capacity, "%s: %s", path, std::strerror(errno));
        return false;
    }
    fifo_ = S_ISFIFO(st.st_mode);
    fd_ = ::open(path, (fifo_ ? O_RDWR : O_RDONLY) | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
        std::snprintf(why, why_capacity, "%s: %s", path, std::strerror(errno));
        return false;
    }
    return true;
}

void ObservationInput::note(LogLevel level, double now, const char* text) {
    if (!log_text(log_, level, now, "%s", text)) ++dropped_;
}

void ObservationInput::Run() {
    follow_balls(monotonic_now());
    if (fd_ < 0) {
        const timespec pause{0, 10000000};
        ::nanosleep(&pause, nullptr);
        return;
    }
    pollfd p{fd_, POLLIN, 0};
    if (fifo_) {
        if (::poll(&p, 1, 10) <= 0) return;
    }
    char buffer[1024];
    const ssize_t got = ::read(fd_, buffer, sizeof buffer);
    if (got <= 0) {  // end of a regular file (or nothing yet): follow it
        const timespec pause{0, 10000000};
        ::nanosleep(&pause, nullptr);
        return;
    }
    const double now = monotonic_now();
    for (ssize_t i = 0; i < got; ++i) {
        const char c = buffer[i];
        if (c == '\n') {
            line_[line_length_] = '\0';
            handle_line(line_, now);
            line_length_ = 0;
        } else if (line_length_ + 1 < sizeof line_) {
            line_[line_length_++] = c;
        }
    }
    // After every line read together: the choice sees all the balls they name.
    follow_balls(now);
}

bool ObservationInput::parse_ball(const char* rest, bool& has_ball, std::uint32_t& ball) {
    while (*rest == ' ' || *rest == '\t') ++rest;
    has_ball = false;
    if (*rest == '\0') return true;
    if (std::strncmp(rest, "ball", 4) != 0 || (rest[4] != ' ' && rest[4] != '\t')) return false;
    rest += 4;
    while (*rest == ' ' || *rest == '\t') ++rest;
    if (*rest < '0' || *rest > '9') return false;
    char* end = nullptr;
    errno = 0;
    const unsigned long n = std::strtoul(rest, &end, 10);
    if (errno != 0 || n > 0xFFFFFFFFul) return false;
    while (*end == ' ' || *end == '\t') ++end;
    if (*end != '\0') return false;
    has_ball = true;
    ball = static_cast<std::uint32_t>(n);
    return true;
}

ObservationInput::BallPath* ObservationInput::ball_slot(std::uint32_t ball, double now) {
    BallPath* free = nullptr;
    for (BallPath& b : balls_) {
        if (b.used && b.prediction.ball == ball) return &b;
        if (free == nullptr && (!b.used || b.prediction.until <= now)) free = &b;
    }
    if (free == nullptr) return nullptr;
    if (current_ == free - balls_) current_ = -1;
    free->used = true;
    free->offered = false;
    return free;
}

void ObservationInput::follow_balls(double now) {
    if (aims_ == nullptr) return;
    for (int i = 0; i < kMaxBalls; ++i) {
        if (balls_[i].used && balls_[i].prediction.until <= now) {
            balls_[i].used = false;
            if (current_ == i) current_ = -1;
        }
    }
    const std::uint32_t taken = handoffs_.aim_taken.load(std::memory_order_acquire);
    // A ball offered before and not aimed at waits for a new line or another motion to start from.
    auto refused = [&](const BallPath& b) { return !b.fresh && b.offered && b.offered_taken == taken; };
    auto offer = [&](BallPath& b) {
        b.fresh = false;
        b.offered = true;
        b.offered_taken = taken;
        const predict::AimDecision d = aims_->on_prediction(b.prediction);
        return d == predict::AimDecision::kFirst || d == predict::AimDecision::kNextBall ||
               d == predict::AimDecision::kReaim;
    };
    if (current_ >= 0) {
        // Its newest path: a re-aim, or kept. Or the arm is at home again with the ball still in
        // flight: its motion was refused or ended early (a fault), and it is offered from home.
        BallPath& b = balls_[current_];
        if (b.fresh || (taken == 0 && b.offered_taken != 0)) (void)offer(b);
    } else {
        // The first D_i crossing first; the next when its aim is too late (or has no pose) from here.
        bool tried[kMaxBalls] = {};
        for (;;) {
            int next = -1;
            for (int i = 0; i < kMaxBalls; ++i) {
                const BallPath& b = balls_[i];
                if (b.used && !tried[i] && !refused(b) &&
                    (next < 0 || b.prediction.until < balls_[next].prediction.until))
                    next = i;
            }
            if (next < 0) break;
            tried[next] = true;
            if (offer(balls_[next])) {
                current_ = next;
                break;
            }
        }
    }
    // Tracked: the ball that has the arm until its D_i crossing, and those waiting for it. The paths
    // are the oracle's word on where each ball is now: this thread's poll is their frame rate.
    bool tracked = false;
    for (int i = 0; i < kMaxBalls; ++i) tracked = tracked || (balls_[i].used && (i == current_ || !refused(balls_[i])));
    if (tracked) handoffs_.perception_frame_time.store(now, std::memory_order_release);
    if (tracked != balls_tracked_) {
        balls_tracked_ = tracked;
        handoffs_.ball_tracked.store(tracked, std::memory_order_release);
    }
}

void ObservationInput::handle_line(const char* line, double received_at) {
    while (*line == ' ' || *line == '\t') ++line;
    if (*line == '\0' || *line == '#') return;
    // A keyword, then its numbers.
    auto keyword = [&](const char* word) {
        const std::size_t n = std::strlen(word);
        return std::strncmp(line, word, n) == 0 && (line[n] == ' ' || line[n] == '\t' || line[n] == '\0');
    };
    // Parses `count` numbers from p; where they end, or null.
    auto numbers = [&](const char* p, double* out, int count) -> const char* {
        for (int i = 0; i < count; ++i) {
            char* end = nullptr;
            out[i] = std::strtod(p, &end);
            if (end == p || !std::isfinite(out[i])) return nullptr;
            p = end;
        }
        return p;
    };
    double v[7];
    if (keyword("lost")) {
        for (BallPath& b : balls_) b.used = false;
        current_ = -1;
        balls_tracked_ = false;
        handoffs_.ball_tracked.store(false, std::memory_order_release);
        return;
    }
    if (keyword("track")) {
        if (numbers(line + 5, v, 1) == nullptr || v[0] < 0.0) {
            note(LogLevel::kWarning, received_at, "perception input: a track line needs AGE >= 0");
            return;
        }
        handoffs_.perception_frame_time.store(received_at - v[0], std::memory_order_release);
        handoffs_.ball_tracked.store(true, std::memory_order_release);
        return;
    }
    if (!keyword("path")) {
        note(LogLevel::kWarning, received_at,
             "perception input: unknown line (want: path AGE PX PY PZ VX VY VZ | track AGE | lost)");
        return;
    }
    const char* rest = numbers(line + 4, v, 7);
    if (rest == nullptr) {
        note(LogLevel::kWarning, received_at, "perception input: a path line needs 7 finite numbers");
        return;
    }
    bool has_ball = false;
    std::uint32_t ball = 0;
    if (!parse_ball(rest, has_ball, ball)) {
        note(LogLevel::kWarning, received_at,
             "perception input: a path line ends after its 7 numbers or with `ball N` (N a whole number)");
        return;
    }
    if (v[0] < 0.0) {
        note(LogLevel::kWarning, received_at, "perception input: AGE must be >= 0");
        return;
    }
    handoffs_.perception_frame_time.store(received_at - v[0], std::memory_order_release);
    // The commit (or the aim) carries the track on; with several balls follow_balls says.
    if (!(has_ball && aims_ != nullptr)) handoffs_.ball_tracked.store(false, std::memory_order_release);
    BallisticPath path;
    path.p0 = Eigen::Vector3d(v[1], v[2], v[3]);
    path.v0 = Eigen::Vector3d(v[4], v[5], v[6]);
    const double t0 = monotonic_now();
    const TableAnswer answer = query_.query_base(path);
    const double t1 = monotonic_now();
    query_timing_.record(static_cast<std::uint64_t>((t1 - t0) * 1e9));
    if (aims_ != nullptr) {
        if (answer.location.status != LocateStatus::kFound) return;
        BallPath* slot = has_ball ? ball_slot(ball, received_at) : nullptr;
        if (has_ball && slot == nullptr) {
            note(LogLevel::kWarning, received_at, "perception input: more balls in flight than kept, path dropped");
            return;
        }
        fit::TrajectoryEstimate& estimate = slot != nullptr ? slot->estimate : estimate_;
        const double observed_at = received_at - v[0];
        estimate.status = fit::FitStatus::kOk;
        estimate.t_ref = observed_at;
        estimate.start.p = path.p0;
        estimate.start.v = path.v0;
        estimate.gravity = path.gravity;
        estimate.k = 0.0;  // the line's path is drag-free
        AimPrediction& p = slot != nullptr ? slot->prediction : single_;
        p = AimPrediction{};
        p.estimate = &estimate;
        p.ball = ball;
        p.from = observed_at + answer.location.outer.time;
        p.until = observed_at + answer.location.inner.time;
        p.crossing = answer.location.inner.point;
        p.observed_at = observed_at;
        p.received_at = received_at;
        p.frames = 1;
        if (answer.status == AnswerStatus::kTrajectory) {
            p.table.record = answer.trajectory;
            p.table.points = answer.control_points;
            p.table.ball_time = observed_at + answer.ball_at_shield_time;
        }
        if (slot != nullptr) {
            slot->fresh = true;  // offered once the lines read with it are in (Run())
            return;
        }
        // One ball at a time: no motion in this intercept yet makes a new ball (a later line may
        // re-aim the same one).
        if (handoffs_.aim_taken.load(std::memory_order_acquire) == 0) aims_->reset();
        (void)aims_->on_prediction(p);
        return;
    }

    InterceptCommit c;
    c.serial = ++serial_;
    c.status = answer.status;
    c.trajectory_id = answer.trajectory_id;
    c.outer_cell = answer.location.outer_cell;
    c.inner_cell = answer.location.inner_cell;
    c.reason = answer.reason;
    c.observed_at = received_at - v[0];
    c.received_at = received_at;
    c.ball_at_shield = answer.status == AnswerStatus::kTrajectory ? answer.ball_at_shield_time : std::nan("");
    c.T_d = v[0];
    c.query_s = t1 - t0;
    c.alternative = query_.fastest_alternative(answer, query_.to_world(path), v[0] + (t1 - t0) + egm_lag_);

    LogRecord r;
    r.kind = LogKind::kPrediction;
    r.level = LogLevel::kInfo;
    r.time = received_at;
    r.payload.prediction = {c.serial, answer.status, c.ball_at_shield, c.query_s};
    std::snprintf(r.text, sizeof r.text, "p0 %.3f %.3f %.3f v0 %.3f %.3f %.3f cells %d/%d trajectory %d", v[1], v[2],
                  v[3], v[4], v[5], v[6], c.outer_cell, c.inner_cell,
                  answer.status == AnswerStatus::kTrajectory ? static_cast<int>(c.trajectory_id) : -1);
    if (!log_.try_push(r)) ++dropped_;
    if (!commits_.try_push(c))
        note(LogLevel::kWarning, received_at, "perception: commit ring full, prediction dropped");
}

}  // namespace parry::daemon
