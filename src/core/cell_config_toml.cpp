// The cell config's entry points: the file, its TOML, and the top level's sections in order.
#include "core/cell_toml_reader.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

namespace parry::cell_toml_detail {

bool Reader::read_cell(const toml::table& root, CellConfig& cell) {
    static constexpr const char* kKeys[] = {"name",   "robot",     "shield",    "protected_object", "domes",
                                            "ball",   "obstacles", "collision", "planner",          "egm",
                                            "camera", "can",       "realtime",  "perception",       "table"};
    if (!check_keys(root, "", kKeys, count_of(kKeys), "the top level")) return false;
    if (!identifier(root, "", "name", cell.name, sizeof cell.name)) return false;
    // Reserved for a later issue: accepted, must be a table, not read yet.
    return read_robot(root, cell.robot) && read_shield(root, cell.shield) && read_ball(root, cell) &&
           read_protected_object(root, cell.protected_object) && read_domes(root, cell) && read_obstacles(root, cell) &&
           read_collision(root, cell.collision) && read_planner(root, cell) && read_egm(root, cell.egm) &&
           read_camera(root, cell.camera) && read_can(root, cell.can) && read_realtime(root, cell.realtime) &&
           read_perception(root, cell.perception) && read_table_signing(root, cell.table_signing);
}

}  // namespace parry::cell_toml_detail

namespace parry {

const char* config_status_name(ConfigStatus status) {
    switch (status) {
        case ConfigStatus::kOk: return "ok";
        case ConfigStatus::kFileError: return "file-error";
        case ConfigStatus::kSyntaxError: return "syntax-error";
        case ConfigStatus::kUnknownKey: return "unknown-key";
        case ConfigStatus::kMissingKey: return "missing-key";
        case ConfigStatus::kWrongType: return "wrong-type";
        case ConfigStatus::kOutOfRange: return "out-of-range";
        case ConfigStatus::kInconsistent: return "inconsistent";
        case ConfigStatus::kUrdfError: return "urdf-error";
    }
    return "?";
}

ConfigStatus parse_cell_config(std::string_view text, const char* path, CellConfig& out, ErrorText& error) {
    error = ErrorText{};
    toml::parse_result parsed;
    if (!parse_toml_text(text, path, parsed, error)) return ConfigStatus::kSyntaxError;

    cell_toml_detail::Reader reader(path, error);
    CellConfig cell;
    if (!reader.read_cell(parsed.table(), cell)) return reader.status();
    out = cell;
    return ConfigStatus::kOk;
}

ConfigStatus load_cell_config(const char* path, CellConfig& out, ErrorText& error) {
    error = ErrorText{};
    if (path == nullptr || path[0] == '\0') {
        error.set("cell config: no path given");
        return ConfigStatus::kFileError;
    }
    std::string text;
    if (!read_text_file(path, kMaxCellTomlBytes, text, error)) return ConfigStatus::kFileError;
    return parse_cell_config(text, path, out, error);
}

}  // namespace parry
