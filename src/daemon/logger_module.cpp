#include "daemon/logger_module.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "daemon/numbered_files.hpp"
#include "execute/setpoint_streamer.hpp"
#include "parry/crc32c.hpp"
#include "parry/ctl_protocol.hpp"

namespace parry::daemon {

namespace {

// One line to stderr with a single write(): no stdio buffer, no allocation.
void emit(LogLevel level, const char* text) {
    char out[512];
    const int n = std::snprintf(out, sizeof out, "parryd[%d]: %s %s\n", static_cast<int>(::getpid()),
                                log_level_name(level), text);
    if (n > 0) {
        const std::size_t size =
            static_cast<std::size_t>(n) < sizeof out ? static_cast<std::size_t>(n) : sizeof out - 1;
        (void)!::write(2, out, size);
    }
}

const char* outcome_name(InterceptEnd outcome) {
    switch (outcome) {
        case InterceptEnd::kCompleted: return "completed";
        case InterceptEnd::kFault: return "fault";
        case InterceptEnd::kAborted: return "aborted";
    }
    return "?";
}

const char* answer_name(AnswerStatus status) {
    switch (status) {
        case AnswerStatus::kTrajectory: return "trajectory";
        case AnswerStatus::kUnreachable: return "unreachable";
        case AnswerStatus::kNoTunnel: return "no-tunnel";
    }
    return "?";
}

void copy_name(char* out, std::size_t capacity, const char* name) { std::snprintf(out, capacity, "%s", name); }

}  // namespace

void LoggerModule::line(LogLevel level, const char* format, ...) {
    char text[400];
    va_list args;
    va_start(args, format);
    std::vsnprintf(text, sizeof text, format, args);
    va_end(args);
    emit(level, text);
}

LoggerModule::LoggerModule(Handoffs& handoffs, const StatusSources& sources, control::TransitionLog& transitions,
                           LogRing& control_log, LogRing& perception_log, SampleRing& samples)
    : handoffs_(handoffs),
      sources_(sources),
      transitions_(transitions),
      control_log_(control_log),
      perception_log_(perception_log),
      samples_(samples) {}

LoggerModule::~LoggerModule() {
    if (ctl_fd_ >= 0) {
        ::close(ctl_fd_);
        ::unlink(ctl_path_);
    }
    if (record_fd_ >= 0) ::close(record_fd_);
}

bool LoggerModule::open_ctl(const char* path, char* why, std::size_t why_capacity) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (std::strlen(path) >= sizeof address.sun_path) {
        std::snprintf(why, why_capacity, "ctl socket path too long: %s", path);
        return false;
    }
    std::snprintf(address.sun_path, sizeof address.sun_path, "%s", path);
    std::snprintf(ctl_path_, sizeof ctl_path_, "%s", path);
    ctl_fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (ctl_fd_ < 0) {
        std::snprintf(why, why_capacity, "ctl socket: %s", std::strerror(errno));
        return false;
    }
    ::unlink(path);
    // Sending to a Unix socket needs write permission on it: owner and group only, so only
    // parryd's group can command it and nobody else can even ask for the status. The socket is
    // created 0600 (umask) and opened to the group after, never briefly open to all.
    const mode_t previous_umask = ::umask(0177);
    const int bound = ::bind(ctl_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address);
    ::umask(previous_umask);
    if (bound != 0 || ::chmod(path, 0660) != 0) {
        std::snprintf(why, why_capacity, "ctl socket %s: %s", path, std::strerror(errno));
        ::close(ctl_fd_);
        ctl_fd_ = -1;
        return false;
    }
    return true;
}

void LoggerModule::set_record_dir(const char* dir) {
    record_dir_ = dir;
    record_base_ = dir != nullptr ? highest_numbered_file(dir, "intercept-", ".txt") : 0;
}

void LoggerModule::add_log(LogRing& ring) {
    if (extra_log_count_ < kMaxExtraLogs) extra_logs_[extra_log_count_++] = &ring;
}

void LoggerModule::watch_table(const TableView& table, std::uint64_t cell_hash, double period) {
    table_ = &table;
    table_hash_ = cell_hash;
    table_period_ = period;
    next_table_check_ = monotonic_now() + period;
}

void LoggerModule::Run() {
    if (ctl_fd_ >= 0) {
        pollfd p{ctl_fd_, POLLIN, 0};
        if (::poll(&p, 1, 10) > 0) serve_ctl();
    } else {
        ::poll(nullptr, 0, 10);
    }
    drain();
    const double now = monotonic_now();
    check_table(now);
    keep_systemd_informed(now);
}

void LoggerModule::check_table(double now) {
    if (table_ == nullptr || now < next_table_check_ || !handoffs_.table_valid.load(std::memory_order_relaxed)) return;
    next_table_check_ = now + table_period_;
    ErrorText error;
    const LoadStatus status = validate_table(table_->data(), table_->size(), "the mapped table", table_hash_,
                                             HashCheck::kVerify, ShardPolicy::kRequireComplete, error);
    ++table_checks_;
    if (status != LoadStatus::kOk) {
        handoffs_.table_valid.store(false, std::memory_order_release);
        char text[400];
        std::snprintf(text, sizeof text, "table re-verification failed (%s): %s", load_status_name(status),
                      error.c_str());
        emit(LogLevel::kError, text);
    }
}

void LoggerModule::keep_systemd_informed(double now) {
    if (notifier_ == nullptr || !notifier_->active()) return;
    const std::uint8_t state = handoffs_.state.load(std::memory_order_relaxed);
    if (state != notified_state_) {
        notified_state_ = state;
        char text[96];
        const auto s = static_cast<control::State>(state);
        std::snprintf(
            text, sizeof text, "STATUS=%s%s%s", control::state_name(s), s == control::State::kFault ? " " : "",
            s == control::State::kFault
                ? control::cause_name(static_cast<control::Cause>(handoffs_.fault_cause.load(std::memory_order_relaxed)))
                : "");
        (void)notifier_->notify(text);
    }
    if (notifier_->watchdog_interval() <= 0.0 || now < next_watchdog_) return;
    // Only a control loop that has run since the last ping earns the next one.
    const std::uint64_t cycles = sources_.control != nullptr ? sources_.control->read().cycles : 0;
    if (cycles == watchdog_cycles_) return;
    watchdog_cycles_ = cycles;
    next_watchdog_ = now + notifier_->watchdog_interval();
    (void)notifier_->notify("WATCHDOG=1");
}

void LoggerModule::flush() { drain(); }

void LoggerModule::serve_ctl() {
    for (;;) {
        unsigned char datagram[sizeof(ctl::Request) + 1];  // one byte more: an over-long datagram is seen as such
        sockaddr_un peer{};
        socklen_t peer_length = sizeof peer;
        const ssize_t got =
            ::recvfrom(ctl_fd_, datagram, sizeof datagram, 0, reinterpret_cast<sockaddr*>(&peer), &peer_length);
        if (got < 0) return;
        static ctl::Response response;  // logger thread only; too large for a small stack
        response = ctl::Response{};
        const auto r = std::memory_order_relaxed;
        ctl::Request request;
        response.result = ctl::parse_request(datagram, static_cast<std::size_t>(got), request);
        if (response.result == ctl::Result::kOk && request.command == ctl::Command::kClearFault) {
            const std::uint32_t id = handoffs_.clear_request.load(r) + 1;
            handoffs_.clear_request.store(id, std::memory_order_release);
            response.result = ctl::Result::kNoAnswer;
            for (int i = 0; i < 200; ++i) {  // the control thread takes it within a cycle or two
                if (handoffs_.clear_ack.load(std::memory_order_acquire) == id) {
                    response.result = static_cast<ctl::Result>(handoffs_.clear_result.load(r));
                    break;
                }
                ::poll(nullptr, 0, 1);
            }
        }
        const auto state = static_cast<control::State>(handoffs_.state.load(r));
        copy_name(response.state, sizeof response.state, control::state_name(state));
        copy_name(response.fault_cause, sizeof response.fault_cause,
                  state == control::State::kFault
                      ? control::cause_name(static_cast<control::Cause>(handoffs_.fault_cause.load(r)))
                      : "");
        copy_name(response.clear_blocker, sizeof response.clear_blocker,
                  response.result == ctl::Result::kClearRefused
                      ? control::cause_name(static_cast<control::Cause>(handoffs_.clear_blocker.load(r)))
                      : "");
        copy_name(response.stream_phase, sizeof response.stream_phase,
                  execute::stream_phase_name(static_cast<execute::StreamPhase>(handoffs_.stream_phase.load(r))));
        response.uptime_s = monotonic_now() - handoffs_.start_time;
        response.allocations_after_init =
            handoffs_.allocations_after_init != nullptr ? handoffs_.allocations_after_init() : 0;
        response.table_valid = handoffs_.table_valid.load(r) ? 1 : 0;
        response.table_checks = table_checks_;
        response.can_open = handoffs_.can.open.load(r) ? 1 : 0;
        const double feedback_time = handoffs_.feedback_time.load(r);
        response.has_feedback = feedback_time >= 0.0 ? 1 : 0;
        response.feedback_age_s = feedback_time >= 0.0 ? monotonic_now() - feedback_time : 0.0;
        for (int j = 0; j < 6; ++j) response.feedback_joints[j] = handoffs_.feedback_joints[j].load(r);
        LiveTrack live[LiveTracks::kCapacity];
        int live_count = 0;
        if (handoffs_.live_tracks.read(live, live_count)) {
            const double answered = monotonic_now();
            response.live_track_count = live_count;
            for (int j = 0; j < live_count; ++j) {
                ctl::TrackStatus& t = response.live_tracks[j];
                t.id = live[j].id;
                t.confirmed = live[j].confirmed ? 1 : 0;
                t.aimed = live[j].aimed ? 1 : 0;
                t.frames = live[j].frames;
                t.inner_in_s = live[j].reaches_inner - answered;
            }
        }
        sources_.collect(response);
        (void)::sendto(ctl_fd_, &response, sizeof response, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&peer),
                       peer_length);
    }
}

void LoggerModule::record_printf(const char* format, ...) {
    if (record_fd_ < 0) return;
    char text[512];
    va_list args;
    va_start(args, format);
    const int n = std::vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (n <= 0) return;
    const std::size_t size = static_cast<std::size_t>(n) < sizeof text ? static_cast<std::size_t>(n) : sizeof text - 1;
    const auto* bytes = reinterpret_cast<const unsigned char*>(text);
    record_crc_ = crc32c_update(record_crc_, bytes, size);
    for (std::size_t i = 0; i < size; ++i) record_lines_ += text[i] == '\n' ? 1 : 0;
    if (::write(record_fd_, text, size) != static_cast<ssize_t>(size))
        emit(LogLevel::kError, "flight record: short write");
}

void LoggerModule::drain_samples(std::uint64_t up_to) {
    SetpointSample s;
    while (samples_.try_pop(s)) {
        if (s.intercept == record_intercept_) {
            record_printf(
                "setpoint %.6f q %.6f %.6f %.6f %.6f %.6f %.6f v %.5f %.5f %.5f %.5f %.5f %.5f "
                "measured %.6f %.6f %.6f %.6f %.6f %.6f%s\n",
                s.time - handoffs_.start_time, s.position[0], s.position[1], s.position[2], s.position[3], s.position[4],
                s.position[5], s.velocity[0], s.velocity[1], s.velocity[2], s.velocity[3], s.velocity[4], s.velocity[5],
                s.measured[0], s.measured[1], s.measured[2], s.measured[3], s.measured[4], s.measured[5],
                s.clamped ? " clamped" : "");
        }
        if (s.intercept > up_to) break;
    }
}

void LoggerModule::write_transition(const control::TransitionRecord& t) {
    const bool fault = t.to == control::State::kFault;
    const bool skip = control::is_skip_cause(t.cause);
    char text[256];
    std::snprintf(text, sizeof text, "state %s -> %s (%s) t=%.3f%s", control::state_name(t.from),
                  control::state_name(t.to), control::cause_name(t.cause), t.time - handoffs_.start_time, "");
    if (t.cause == control::Cause::kSkipBudget || t.cause == control::Cause::kInterceptCommitted) {
        const std::size_t used = std::strlen(text);
        std::snprintf(text + used, sizeof text - used, " slack=%.3f s", t.detail);
    }
    emit(fault ? LogLevel::kError : (skip ? LogLevel::kWarning : LogLevel::kInfo), text);
    record_printf("transition %.6f %s -> %s %s\n", t.time - handoffs_.start_time, control::state_name(t.from),
                  control::state_name(t.to), control::cause_name(t.cause));
}

void LoggerModule::write_record(const LogRecord& r) {
    char text[400];
    const double t = r.time - handoffs_.start_time;
    switch (r.kind) {
        case LogKind::kText:
        case LogKind::kFault:
            std::snprintf(text, sizeof text, "%s t=%.3f", r.text, t);
            record_printf("event %.6f %s\n", t, r.text);
            break;
        case LogKind::kPrediction: {
            const PredictionLog& p = r.payload.prediction;
            std::snprintf(text, sizeof text, "prediction %llu: %s: %s ball-at-shield=%.3f s query=%.0f ns t=%.3f",
                          static_cast<unsigned long long>(p.serial), answer_name(p.status), r.text, p.ball_at_shield,
                          p.work * 1e9, t);
            std::snprintf(last_prediction_, sizeof last_prediction_, "%s %s ball-at-shield %.6f query-ns %.0f",
                          answer_name(p.status), r.text, p.ball_at_shield, p.work * 1e9);
            break;
        }
        case LogKind::kInterceptStart: {
            const InterceptStartLog& start = r.payload.start;
            std::snprintf(text, sizeof text, "intercept %llu started: %s T_t=%.3f T_e=%.3f slack=%.3f s t=%.3f",
                          static_cast<unsigned long long>(start.intercept), r.text, start.T_t, start.T_e, start.slack,
                          t);
            if (record_dir_ != nullptr) {
                if (record_fd_ >= 0) ::close(record_fd_);
                char path[600];
                std::snprintf(path, sizeof path, "%s/intercept-%04llu.txt", record_dir_,
                              static_cast<unsigned long long>(record_base_ + start.intercept));
                record_fd_ = ::open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
                record_intercept_ = start.intercept;
                record_crc_ = kCrc32cInit;
                record_lines_ = 0;
                if (record_fd_ < 0) {
                    char why[700];
                    std::snprintf(why, sizeof why, "flight record %s: %s", path, std::strerror(errno));
                    emit(LogLevel::kError, why);
                }
                record_printf(
                    "parryd flight record, intercept %llu\nprediction %s\nstart %.6f %s\n"
                    "budget T_t %.6f T_e %.6f slack %.6f\n",
                    static_cast<unsigned long long>(start.intercept), last_prediction_, t, r.text, start.T_t, start.T_e,
                    start.slack);
            }
            break;
        }
        case LogKind::kInterceptEnd: {
            const InterceptEndLog& end = r.payload.end;
            std::snprintf(text, sizeof text, "intercept %llu %s (%s) after %.3f s, %u clamped setpoints t=%.3f",
                          static_cast<unsigned long long>(end.intercept), outcome_name(end.outcome),
                          control::cause_name(end.cause), end.duration, end.clamps, t);
            if (record_fd_ >= 0 && record_intercept_ == end.intercept) {
                drain_samples(end.intercept);
                record_printf("outcome %s %s duration %.6f clamped %u\n", outcome_name(end.outcome),
                              control::cause_name(end.cause), end.duration, end.clamps);
                const std::uint32_t crc = crc32c_final(record_crc_);
                record_printf("end lines %llu crc32c %08x\n", static_cast<unsigned long long>(record_lines_),
                              static_cast<unsigned>(crc));
                if (::fsync(record_fd_) != 0) emit(LogLevel::kError, "flight record: fsync failed");
                ::close(record_fd_);
                record_fd_ = -1;
                // The new name must survive a power cut too.
                const int dir_fd = ::open(record_dir_, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
                if (dir_fd < 0 || ::fsync(dir_fd) != 0) emit(LogLevel::kError, "flight record: directory fsync failed");
                if (dir_fd >= 0) ::close(dir_fd);
            }
            break;
        }
    }
    emit(r.level, text);
}

void LoggerModule::drain() {
    // Predictions first (they cause the transitions), then transitions, then the control records.
    LogRecord r;
    while (perception_log_.try_pop(r)) write_record(r);
    control::TransitionRecord t;
    while (transitions_.try_pop(t)) write_transition(t);
    while (control_log_.try_pop(r)) write_record(r);
    for (int i = 0; i < extra_log_count_; ++i) {
        while (extra_logs_[i]->try_pop(r)) write_record(r);
    }
    drain_samples(~0ull);
}

}  // namespace parry::daemon
