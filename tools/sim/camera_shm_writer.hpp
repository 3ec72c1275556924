#pragma once
// The simulated cell's side of the camera shared memory (include/parry/camera_frame.hpp has the
// layout and the protocol). parryd's ShmSource reads it. The segment is created (replacing a
// stale one) by create() and unlinked by the destructor.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "parry/camera_frame.hpp"

namespace parry::sim {

class CameraShmWriter {
public:
    // `width` is the whole side-by-side image. nullptr with `error` set on failure.
    static std::unique_ptr<CameraShmWriter> create(const std::string& name, int width, int height, PixelFormat format,
                                                   int slots, std::string& error);
    ~CameraShmWriter();
    CameraShmWriter(const CameraShmWriter&) = delete;
    CameraShmWriter& operator=(const CameraShmWriter&) = delete;

    // Publishes the next frame (numbers count from 1) and returns its number, 0 if `bytes` is
    // not height * stride. A `number` past the next one leaves a gap in the numbers (the frames
    // a camera dropped); 0 or one not past the last published: the next number.
    std::uint64_t publish(const std::uint8_t* pixels, std::size_t bytes, double capture_time, std::uint64_t number = 0);
    // Lock-step: waits until the reader has acknowledged `frame`. False after `timeout` s.
    [[nodiscard]] bool wait_acknowledged(std::uint64_t frame, double timeout) const;
    [[nodiscard]] std::uint64_t published() const;
    [[nodiscard]] std::uint64_t acknowledged() const;
    [[nodiscard]] int stride() const { return stride_; }

private:
    CameraShmWriter() = default;

    std::string name_;
    CameraShmHeader* header_ = nullptr;
    std::size_t bytes_ = 0;
    int width_ = 0;
    int height_ = 0;
    int stride_ = 0;
    PixelFormat format_ = PixelFormat::kBgr24;
};

}  // namespace parry::sim
