// parryd: the controller firmware. This is its start-up so far — load and validate the cell
// config, compute the cell hash from the config and the URDF, map the flashed table (one file,
// or the A/B slots with fallback) and verify it against the cell. The control loop, EGM,
// watchdogs and perception arrive with their issues; until then `--check` is the only mode.
//
//   parryd --cell CELL.toml (--table FILE | --slots DIR) --check
#include <cstdio>
#include <cstring>

#include "parry/cell_config_toml.hpp"
#include "parry/cell_hash.hpp"
#include "parry/table_loader.hpp"

namespace {

// Static, so start-up needs no allocation beyond toml++'s while parsing.
parry::CellConfig g_cell;
unsigned char g_urdf_scratch[parry::kMaxUrdfBytes];

int usage(const char* problem) {
    std::fprintf(stderr, "parryd: %s\nusage: parryd --cell CELL.toml (--table FILE | --slots DIR) --check\n", problem);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    const char* cell_path = nullptr;
    const char* table_path = nullptr;
    const char* slots_dir = nullptr;
    bool check = false;
    for (int i = 1; i < argc; ++i) {
        const bool has_value = i + 1 < argc;
        if (std::strcmp(argv[i], "--cell") == 0 && has_value) {
            cell_path = argv[++i];
        } else if (std::strcmp(argv[i], "--table") == 0 && has_value) {
            table_path = argv[++i];
        } else if (std::strcmp(argv[i], "--slots") == 0 && has_value) {
            slots_dir = argv[++i];
        } else if (std::strcmp(argv[i], "--check") == 0) {
            check = true;
        } else {
            return usage("unknown or incomplete argument");
        }
    }
    if (cell_path == nullptr) return usage("--cell is required");
    if ((table_path == nullptr) == (slots_dir == nullptr)) return usage("give exactly one of --table and --slots");
    if (!check) return usage("only --check is implemented so far: the control loop is not");

    parry::ErrorText error;
    if (parry::load_cell_config(cell_path, g_cell, error) != parry::ConfigStatus::kOk) {
        std::fprintf(stderr, "parryd: config: %s\n", error.c_str());
        return 1;
    }
    std::uint64_t hash = 0;
    const parry::FileStatus urdf = parry::cell_hash_from_urdf_file(g_cell, g_urdf_scratch, sizeof g_urdf_scratch, hash);
    if (urdf != parry::FileStatus::kOk) {
        std::fprintf(stderr, "parryd: %s: cannot read the URDF: %s\n", g_cell.robot.urdf_path,
                     parry::file_status_name(urdf));
        return 1;
    }
    parry::TableView table;
    char slot = '-';
    const parry::LoadStatus status = table_path != nullptr ? table.open(table_path, hash, error)
                                                           : parry::open_active_slot(slots_dir, hash, table, error, &slot);
    if (status != parry::LoadStatus::kOk) {
        std::fprintf(stderr, "parryd: table refused (%s): %s\n", parry::load_status_name(status), error.c_str());
        return 1;
    }
    // A fallback to the other slot succeeds but leaves a note that must reach the log.
    if (!error.empty()) std::fprintf(stderr, "parryd: warning: %s\n", error.c_str());
    char source[16] = "";
    if (slots_dir != nullptr) std::snprintf(source, sizeof source, " (slot %c)", slot);
    std::printf("parryd: cell '%s' (hash %016llx): table ok%s: %u tunnels, %u trajectories, built by %s\n",
                g_cell.name, static_cast<unsigned long long>(hash), source, table.tunnel_count(),
                table.trajectory_count(), table.header().tool_version);
    return 0;
}
