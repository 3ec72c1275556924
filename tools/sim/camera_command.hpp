#pragma once
// `parry-sim camera ...`: renders a simulated throw with the cell's stereo camera into a
// recording and/or the camera shared memory. camera_command.cpp has the options.
namespace parry::sim {

int camera_command(int argc, char** argv);  // argv[0] is "camera"
// `parry-sim camera --board ...`: hand-eye calibration images (board_images_command.cpp).
int board_images_command(int argc, char** argv);

}  // namespace parry::sim
