#pragma once
// parryd's camera sources behind one interface: a V4L2 UVC stereo camera (v4l2_source.hpp), a
// recording played back at its timestamps (replay_source.hpp) and the simulated cell's shared
// memory (shm_source.hpp). open_camera_source() picks the one [camera] names.
//
//   CameraSources sources;                       // static storage, one of each
//   ErrorText error;
//   CameraSource* camera = open_camera_source(cell.camera, sources, error);   // init time
//   StereoFrameView frame;
//   while (camera->next(frame, 0.1) == CameraStatus::kOk) {   // the perception thread
//       ... detect ...
//       camera->done(frame);                     // shm: acknowledges to a lock-step simulator
//   }
//
// No heap after open(); next() blocks for at most its timeout (the perception thread is not
// the real-time control thread). Errors are values; error() says what went wrong, naming the
// device or file.
#include <cstdint>

#include "parry/camera_frame.hpp"
#include "parry/error_text.hpp"

namespace parry::camera {

enum class CameraStatus : std::uint8_t {
    kOk = 0,
    kTimeout,      // no new frame within the timeout
    kEndOfStream,  // replay: no more frames
    kNotOpen,      // next() before a successful open()
    kDeviceError,  // the device or shared memory is missing, refuses a call, or vanished
    kFormatError,  // the device cannot deliver the configured size/format/rate, or a frame has another one
    kFileError,    // a recording cannot be opened or read
    kCorrupt,      // a recording or shm header that is not ours or is damaged
    kReplaced,     // shm: the writer restarted with a new segment, now followed (no frame this call)
};

[[nodiscard]] constexpr const char* camera_status_name(CameraStatus s) {
    switch (s) {
        case CameraStatus::kOk: return "ok";
        case CameraStatus::kTimeout: return "timeout";
        case CameraStatus::kEndOfStream: return "end-of-stream";
        case CameraStatus::kNotOpen: return "not-open";
        case CameraStatus::kDeviceError: return "device-error";
        case CameraStatus::kFormatError: return "format-error";
        case CameraStatus::kFileError: return "file-error";
        case CameraStatus::kCorrupt: return "corrupt";
        case CameraStatus::kReplaced: return "replaced";
    }
    return "?";
}

class CameraSource {
public:
    virtual ~CameraSource() = default;
    // The next frame, waiting up to `timeout` s. On kOk `frame` is valid until the next call.
    [[nodiscard]] virtual CameraStatus next(StereoFrameView& frame, double timeout) = 0;
    // The caller has finished with `frame`. Sources that lend their buffers get them back here.
    virtual void done(const StereoFrameView& frame) = 0;
    // The frame's pixels were not overwritten while the caller used them (shm seqlock).
    [[nodiscard]] virtual bool intact(const StereoFrameView& frame) const = 0;
    virtual void close() = 0;
    [[nodiscard]] const ErrorText& error() const { return error_; }

protected:
    CameraStatus fail(CameraStatus status, ErrorText text) {
        error_ = text;
        return status;
    }
    ErrorText error_;
};

}  // namespace parry::camera
