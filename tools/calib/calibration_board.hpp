#pragma once
// The hand-eye calibration board: a chessboard of `columns` x `rows` inner corners, squares of
// side `square` m, with a white margin of one square around the squares. Its frame (OpenCV's
// object-point convention): the origin at the first inner corner, x along a row of corners, y
// down the columns, z into the board; the printed face is on the -z side. The renderer of the
// simulated cell (tools/sim/board_camera.hpp) and the detector (board_detection.hpp) both take
// the board from here, so they cannot disagree about where its corners are.
//
//   BoardSpec board;
//   if (!parse_board_spec("chessboard:7x6:0.03", board, error)) ...
#include <Eigen/Core>
#include <string>
#include <vector>

namespace parry::calib {

struct BoardSpec {
    int columns = 0;      // inner corners along x
    int rows = 0;         // inner corners along y
    double square = 0.0;  // m

    // The inner corners in the board frame, row by row (what cv::findChessboardCorners orders).
    [[nodiscard]] std::vector<Eigen::Vector3d> corners() const;
    // The printed face's brightness at board point (x, y) (m, board frame): 0 black, 1 white,
    // -1 off the board.
    [[nodiscard]] double shade(double x, double y) const;
    // The board's centre in its own frame.
    [[nodiscard]] Eigen::Vector3d centre() const;
};

// "chessboard:COLUMNSxROWS:SQUARE", e.g. "chessboard:7x6:0.03" (corners 3..30 each way, square
// 0.005..0.5 m, one count odd and the other even so the board's orientation is unambiguous).
[[nodiscard]] bool parse_board_spec(const std::string& text, BoardSpec& out, std::string& error);

}  // namespace parry::calib
