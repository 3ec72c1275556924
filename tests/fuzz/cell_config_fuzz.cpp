// The cell config parser (board/<cell>/cell.toml, every section incl. [camera], [perception],
// [can] and [realtime]) on arbitrary text. Run from the repository root: the text is parsed as
// if it were board/sim/cell.toml, so its relative robot.urdf and calibration paths resolve to
// the real files and the fuzzer gets past them to the later sections.
// fuzz-dict: tests/fuzz/cell_config.dict
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "parry/cell_config_toml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    parry::CellConfig cell;
    parry::ErrorText error;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    (void)parry::parse_cell_config(text, "board/sim/cell.toml", cell, error);
    return 0;
}
