#include "camera/open_camera.hpp"

namespace parry::camera {

CameraSource* open_camera_source(const CameraConfig& config, CameraSources& sources, ErrorText& error) {
    CameraSource* source = nullptr;
    CameraStatus status = CameraStatus::kOk;
    switch (config.source) {
        case CameraSourceKind::kV4l2:
            source = &sources.v4l2;
            status = sources.v4l2.open(config);
            break;
        case CameraSourceKind::kReplay:
            source = &sources.replay;
            status = sources.replay.open(config.replay_path, true);
            break;
        case CameraSourceKind::kShm:
            source = &sources.shm;
            status = sources.shm.open(config.shm_name);
            break;
    }
    if (status != CameraStatus::kOk) {
        error = source->error();
        return nullptr;
    }
    return source;
}

}  // namespace parry::camera
