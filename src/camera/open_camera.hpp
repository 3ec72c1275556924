#pragma once
// Picks and opens the camera source [camera] names. CameraSources holds one of each kind so
// parryd can keep it in static storage; the returned pointer points into it.
#include "camera/camera_source.hpp"
#include "camera/replay_source.hpp"
#include "camera/shm_source.hpp"
#include "camera/v4l2_source.hpp"
#include "parry/cell_config.hpp"

namespace parry::camera {

struct CameraSources {
    V4l2Source v4l2;
    ReplaySource replay;
    ShmSource shm;
};

// nullptr with `error` set when the source cannot be opened.
[[nodiscard]] CameraSource* open_camera_source(const CameraConfig& config, CameraSources& sources, ErrorText& error);

}  // namespace parry::camera
