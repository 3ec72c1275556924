#include "calib/calibration_board.hpp"

#include <cmath>
#include <cstdio>

namespace parry::calib {

std::vector<Eigen::Vector3d> BoardSpec::corners() const {
    std::vector<Eigen::Vector3d> out;
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < columns; ++c) out.emplace_back(c * square, r * square, 0.0);
    }
    return out;
}

double BoardSpec::shade(double x, double y) const {
    // Squares span [-square, columns * square] x [-square, rows * square]; the margin one more.
    const double u = x / square + 1.0, v = y / square + 1.0;
    if (u < -1.0 || v < -1.0 || u > columns + 2.0 || v > rows + 2.0) return -1.0;
    if (u < 0.0 || v < 0.0 || u >= columns + 1.0 || v >= rows + 1.0) return 1.0;
    const long i = static_cast<long>(std::floor(u)), j = static_cast<long>(std::floor(v));
    return (i + j) % 2 == 0 ? 0.0 : 1.0;
}

Eigen::Vector3d BoardSpec::centre() const { return {0.5 * (columns - 1) * square, 0.5 * (rows - 1) * square, 0.0}; }

bool parse_board_spec(const std::string& text, BoardSpec& out, std::string& error) {
    int columns = 0, rows = 0, used = 0;
    double square = 0.0;
    if (std::sscanf(text.c_str(), "chessboard:%dx%d:%lf%n", &columns, &rows, &square, &used) != 3 ||
        used != static_cast<int>(text.size())) {
        error = "board \"" + text +
                "\": expected chessboard:COLUMNSxROWS:SQUARE (inner corners, square side in m), "
                "e.g. chessboard:7x6:0.03";
        return false;
    }
    if (columns < 3 || rows < 3 || columns > 30 || rows > 30) {
        error = "board \"" + text + "\": 3..30 inner corners each way";
        return false;
    }
    if ((columns + rows) % 2 == 0) {
        error = "board \"" + text +
                "\": one corner count odd, the other even (otherwise the board looks the same turned by "
                "180 deg and its pose is ambiguous)";
        return false;
    }
    if (!(square >= 0.005 && square <= 0.5)) {
        error = "board \"" + text + "\": the square side is in m, 0.005..0.5";
        return false;
    }
    out = BoardSpec{columns, rows, square};
    return true;
}

}  // namespace parry::calib
