#include "daemon/frame_recorder.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <new>

#include "control/state_machine.hpp"
#include "daemon/numbered_files.hpp"

namespace parry::daemon {

namespace {

unsigned long long ull(std::uint64_t v) { return static_cast<unsigned long long>(v); }

// The whole buffer, through short writes and signals; false with errno set.
bool write_all(int fd, const void* data, std::size_t size) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    while (size > 0) {
        const ssize_t n = ::write(fd, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            if (n == 0) errno = EIO;
            return false;
        }
        p += n;
        size -= static_cast<std::size_t>(n);
    }
    return true;
}

void pause_10ms() {
    const timespec pause{0, 10000000};
    ::nanosleep(&pause, nullptr);
}

}  // namespace

FrameRecorder::Setup FrameRecorder::init(const char* dir, double seconds, const CameraConfig& camera, char* why,
                                         std::size_t why_capacity) {
    if (!(seconds > 0.0 && seconds <= kMaxSeconds)) {
        std::snprintf(why, why_capacity, "--record-seconds %g: must be more than 0 and at most %g s", seconds,
                      kMaxSeconds);
        return Setup::kFailed;
    }
    if (std::strlen(dir) >= sizeof dir_) {
        std::snprintf(why, why_capacity, "--record-frames: the directory's path is longer than %zu bytes",
                      sizeof dir_ - 1);
        return Setup::kFailed;
    }
    std::snprintf(dir_, sizeof dir_, "%s", dir);
    fps_ = camera.fps;
    exposure_ = camera.exposure;
    capacity_ = static_cast<std::size_t>(std::ceil(seconds * camera.fps));
    if (capacity_ < 2) capacity_ = 2;
    slot_bytes_ = static_cast<std::size_t>(2 * camera.width) * static_cast<std::size_t>(camera.height) * 3;
    slots_.reset(new (std::nothrow) Slot[capacity_]);
    pixels_.reset(new (std::nothrow) std::uint8_t[capacity_ * slot_bytes_]);
    const double megabytes = static_cast<double>(capacity_ * slot_bytes_) / 1e6;
    if (!slots_ || !pixels_) {
        std::snprintf(why, why_capacity, "--record-frames: no memory for a ring of %zu frames (%.0f MB)", capacity_,
                      megabytes);
        return Setup::kFailed;
    }
    next_number_ = highest_numbered_file(dir, "track-", ".rec") + 1;
    struct stat st {};
    if (::stat(dir, &st) != 0 || !S_ISDIR(st.st_mode) || ::access(dir, W_OK | X_OK) != 0) {
        std::snprintf(why, why_capacity, "--record-frames %s: %s: no track can be written there", dir,
                      ::stat(dir, &st) != 0  ? std::strerror(errno)
                      : !S_ISDIR(st.st_mode) ? "not a directory"
                                             : "not writable");
        return Setup::kDirUnusable;
    }
    std::snprintf(why, why_capacity,
                  "recording tracks to %s (from track-%04llu.rec): a ring of %zu frames (%.2f s, %.0f MB)", dir,
                  ull(next_number_), capacity_, static_cast<double>(capacity_) / fps_, megabytes);
    return Setup::kReady;
}

void FrameRecorder::capture(const StereoFrameView& frame, const camera::CameraSource& source) {
    const std::uint64_t released = released_.load(std::memory_order_acquire);
    while (pending_count_ > 0 && !pending_[0].open && released >= pending_[0].end) {
        for (std::size_t i = 1; i < pending_count_; ++i) pending_[i - 1] = pending_[i];
        --pending_count_;
    }
    const std::uint64_t bytes = static_cast<std::uint64_t>(frame.stride) * static_cast<std::uint64_t>(frame.height);
    // Storing frame head_ overwrites frame head_ - capacity_: only if the recorder is done with it.
    const bool full =
        pending_count_ > 0 && head_ - (released > pending_[0].start ? released : pending_[0].start) >= capacity_;
    if (full || bytes > slot_bytes_ || frame.data == nullptr) {
        ++intake_.frames_lost;
        intake_board_.publish(intake_);
        if (!losing_) {
            losing_ = true;
            log_text(log_, LogLevel::kWarning, monotonic_now(), "recording: frame %llu not recorded: %s",
                     ull(frame.sequence),
                     full ? "the ring is full of track frames not yet written" : "larger than a slot");
        }
        return;
    }
    const std::size_t i = head_ % capacity_;
    std::memcpy(pixels_.get() + i * slot_bytes_, frame.data, bytes);
    if (!source.intact(frame)) return;  // torn while copied: a replay would take it as whole
    losing_ = false;
    Slot& s = slots_[i];
    s.sequence = frame.sequence;
    s.capture_time = frame.capture_time;
    s.width = static_cast<std::uint32_t>(frame.width);
    s.height = static_cast<std::uint32_t>(frame.height);
    s.stride = static_cast<std::uint32_t>(frame.stride);
    s.bytes = static_cast<std::uint32_t>(bytes);
    s.format = frame.format;
    ++head_;
}

void FrameRecorder::track_started() {
    if (pending_count_ == kMaxPending) {
        missing_track_ = true;
        ++intake_.tracks_missed;
        intake_board_.publish(intake_);
        log_text(log_, LogLevel::kWarning, monotonic_now(),
                 "recording: %zu tracks wait to be written: this one is not recorded", kMaxPending);
        return;
    }
    // Back from the newest frame (the first detection) over the pre-roll, within what the ring
    // still holds and after the previous track.
    std::uint64_t start = head_;
    const std::uint64_t oldest = head_ > capacity_ ? head_ - capacity_ : 0;
    const std::uint64_t floor = oldest > last_track_end_ ? oldest : last_track_end_;
    if (head_ > floor) {
        const double from = slots_[(head_ - 1) % capacity_].capture_time - kPreRoll;
        start = head_ - 1;
        while (start > floor && slots_[(start - 1) % capacity_].capture_time >= from) --start;
    }
    pending_[pending_count_++] = Span{start, 0, true, 0.0};
}

void FrameRecorder::track_ended() {
    if (missing_track_) {
        missing_track_ = false;
        return;
    }
    if (pending_count_ == 0 || !pending_[pending_count_ - 1].open) return;
    Span& span = pending_[pending_count_ - 1];
    if (span.start == head_) {  // the ring was full all along
        --pending_count_;
        ++intake_.tracks_missed;
        intake_board_.publish(intake_);
        log_text(log_, LogLevel::kWarning, monotonic_now(),
                 "recording: the ring kept no frame of this track: not recorded");
        return;
    }
    span.open = false;
    span.end = head_;
    span.ended_at = monotonic_now();
    last_track_end_ = head_;
    (void)ended_.try_push(span);  // never full: it holds no more than the pending tracks
}

bool FrameRecorder::arm_done() const {
    const auto state = static_cast<control::State>(handoffs_.state.load(std::memory_order_relaxed));
    return state != control::State::kTracking && state != control::State::kExecuting &&
           state != control::State::kHold && state != control::State::kReturning;
}

void FrameRecorder::Run() {
    if (!have_track_) have_track_ = ended_.try_pop(writing_);
    if (!have_track_ || (!arm_done() && monotonic_now() - writing_.ended_at < kMaxWait)) {
        pause_10ms();
        return;
    }
    write_track(writing_);
    released_.store(writing_.end, std::memory_order_release);
    have_track_ = false;
}

void FrameRecorder::write_track(const Span& span) {
    char name[32];
    std::snprintf(name, sizeof name, "track-%04llu.rec", ull(next_number_));
    char path[kPathCapacity + 48], part[kPathCapacity + 56];
    std::snprintf(path, sizeof path, "%s/%s", dir_, name);
    std::snprintf(part, sizeof part, "%s.part", path);
    // Copies: a slot may be overwritten as soon as its frame is written (released_).
    const Slot first = slots_[span.start % capacity_];
    Slot last = first;
    const RecordingHeader header =
        recording_header(first.format, first.width, first.height, first.stride, fps_, exposure_);
    const int fd = ::open(part, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    std::uint64_t written = 0;
    const char* failure = nullptr;
    int failure_errno = 0;
    if (fd < 0) {
        failure = "cannot create";
        failure_errno = errno;
    } else if (!write_all(fd, &header, sizeof header)) {
        failure = "cannot write";
        failure_errno = errno;
    }
    for (std::uint64_t k = span.start; failure == nullptr && k < span.end; ++k) {
        const Slot& s = slots_[k % capacity_];
        if (s.width != first.width || s.height != first.height || s.stride != first.stride ||
            s.format != first.format) {
            log_text(log_, LogLevel::kWarning, monotonic_now(),
                     "recording %s: frame %llu has another shape: the file ends before it", name, ull(s.sequence));
            break;
        }
        const RecordingFrame record{kRecordingFrameMagic, s.bytes, s.sequence, s.capture_time};
        if (!write_all(fd, &record, sizeof record) || !write_all(fd, pixels(k), s.bytes)) {
            failure = "cannot write";
            failure_errno = errno;
            break;
        }
        ++written;
        last = s;
        released_.store(k + 1, std::memory_order_release);
    }
    if (failure == nullptr && ::fsync(fd) != 0) {
        failure = "cannot fsync";
        failure_errno = errno;
    }
    if (fd >= 0 && ::close(fd) != 0 && failure == nullptr) {
        failure = "cannot close";
        failure_errno = errno;
    }
    if (failure == nullptr && ::rename(part, path) != 0) {
        failure = "cannot rename its .part";
        failure_errno = errno;
    }
    if (failure != nullptr) {
        if (fd >= 0) ::unlink(part);
        ++written_.write_failures;
        written_board_.publish(written_);
        log_text(log_, LogLevel::kError, monotonic_now(), "recording %s: %s: %s after %llu of %llu frames: not written",
                 name, failure, std::strerror(failure_errno), ull(written), ull(span.end - span.start));
        return;
    }
    // The new name must survive a power cut too.
    const int dir_fd = ::open(dir_, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir_fd < 0 || ::fsync(dir_fd) != 0) {
        log_text(log_, LogLevel::kWarning, monotonic_now(), "recording %s: directory fsync failed: %s", name,
                 std::strerror(errno));
    }
    if (dir_fd >= 0) ::close(dir_fd);
    ++next_number_;
    written_.frames += written;
    ++written_.tracks;
    written_board_.publish(written_);
    log_text(log_, LogLevel::kInfo, monotonic_now(), "recording %s: %llu frames, sequence %llu..%llu, %.3f s", name,
             ull(written), ull(first.sequence), ull(last.sequence), last.capture_time - first.capture_time);
}

}  // namespace parry::daemon
