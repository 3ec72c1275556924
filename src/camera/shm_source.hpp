#pragma once
// Frames from the simulated cell through POSIX shared memory (camera_frame.hpp's layout). The
// pixels are not copied: the view points into the mapping and intact() re-checks the slot's
// seqlock after use. done() acknowledges the frame, which a lock-step simulator waits for.
#include <cstddef>
#include <cstdint>

#include "camera/camera_source.hpp"

namespace parry::camera {

class ShmSource final : public CameraSource {
public:
    ShmSource() = default;
    ~ShmSource() override { close(); }
    ShmSource(const ShmSource&) = delete;
    ShmSource& operator=(const ShmSource&) = delete;

    // Maps `name` (e.g. "/parry-camera"); the writer must have created it.
    [[nodiscard]] CameraStatus open(const char* name);
    // Polls `published` every 100 us until a frame newer than the last one handed out arrives.
    // While none comes, once a second: if the name now holds another segment (the writer
    // restarted: it unlinks and creates anew) the new one is mapped in place of the dead one.
    [[nodiscard]] CameraStatus next(StereoFrameView& frame, double timeout) override;
    void done(const StereoFrameView& frame) override;
    [[nodiscard]] bool intact(const StereoFrameView& frame) const override;
    void close() override;

private:
    char name_[64] = {};
    CameraShmHeader* header_ = nullptr;
    std::size_t mapped_bytes_ = 0;
    CameraShmLayout layout_;  // checked at open(); the header in the mapping may change afterwards
    std::uint64_t last_ = 0;
    // The mapped segment's identity, to notice a new one under the same name.
    unsigned long long device_ = 0, inode_ = 0;
    double next_identity_check_ = 0.0;

    // True if the name still refers to the mapped segment (or to nothing: the writer is gone and
    // its frames stay readable until another writer comes).
    [[nodiscard]] bool still_the_mapped_segment() const;
};

}  // namespace parry::camera
