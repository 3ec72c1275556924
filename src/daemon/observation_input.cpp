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

ObservationInput::ObservationInput(const TableQuery& query, CommitRing& commits, SharedStatus& shared, double egm_lag)
    : query_(query), commits_(commits), shared_(shared), egm_lag_(egm_lag) {}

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
}

void ObservationInput::handle_line(const char* line, double received_at) {
    while (*line == ' ' || *line == '\t') ++line;
    if (*line == '\0' || *line == '#') return;
    // A keyword, then its numbers.
    auto keyword = [&](const char* word) {
        const std::size_t n = std::strlen(word);
        return std::strncmp(line, word, n) == 0 && (line[n] == ' ' || line[n] == '\t' || line[n] == '\0');
    };
    auto numbers = [&](const char* p, double* out, int count) {
        for (int i = 0; i < count; ++i) {
            char* end = nullptr;
            out[i] = std::strtod(p, &end);
            if (end == p || !std::isfinite(out[i])) return false;
            p = end;
        }
        return true;
    };
    double v[7];
    if (keyword("lost")) {
        shared_.ball_tracked.store(false, std::memory_order_release);
        return;
    }
    if (keyword("track")) {
        if (!numbers(line + 5, v, 1) || v[0] < 0.0) {
            note(LogLevel::kWarning, received_at, "perception input: a track line needs AGE >= 0");
            return;
        }
        shared_.perception_frame_time.store(received_at - v[0], std::memory_order_release);
        shared_.ball_tracked.store(true, std::memory_order_release);
        return;
    }
    if (!keyword("path")) {
        note(LogLevel::kWarning, received_at,
             "perception input: unknown line (want: path AGE PX PY PZ VX VY VZ | track AGE | lost)");
        return;
    }
    if (!numbers(line + 4, v, 7)) {
        note(LogLevel::kWarning, received_at, "perception input: a path line needs 7 finite numbers");
        return;
    }
    if (v[0] < 0.0) {
        note(LogLevel::kWarning, received_at, "perception input: AGE must be >= 0");
        return;
    }
    shared_.perception_frame_time.store(received_at - v[0], std::memory_order_release);
    shared_.ball_tracked.store(false, std::memory_order_release);  // the commit carries the track on
    BallisticPath path;
    path.p0 = Eigen::Vector3d(v[1], v[2], v[3]);
    path.v0 = Eigen::Vector3d(v[4], v[5], v[6]);
    const double t0 = monotonic_now();
    const TableAnswer answer = query_.query_base(path);
    const double t1 = monotonic_now();
    shared_.query.record(static_cast<std::uint64_t>((t1 - t0) * 1e9));
    if (aims_ != nullptr) {
        if (answer.location.status != LocateStatus::kFound) return;
        const double observed_at = received_at - v[0];
        estimate_.status = fit::FitStatus::kOk;
        estimate_.t_ref = observed_at;
        estimate_.start.p = path.p0;
        estimate_.start.v = path.v0;
        estimate_.gravity = path.gravity;
        estimate_.k = 0.0;  // the line's path is drag-free
        AimPrediction p;
        p.estimate = &estimate_;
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
        // No motion in this intercept yet: a new ball (a later line may re-aim the same one).
        if (shared_.aim_taken.load(std::memory_order_acquire) == 0) aims_->reset();
        aims_->on_prediction(p);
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
