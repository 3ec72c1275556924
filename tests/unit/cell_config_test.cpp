// cell.toml loading and validation (include/parry/cell_config_toml.hpp), cell_hash() and
// read_small_file() (include/parry/cell_hash.hpp).
//
// The broken-file tests generate their variants from one valid document held as sections of
// (key, value) entries, write each variant as a real file in a fresh temporary folder next to a
// small URDF, and load it. Every rejection must name the file and the offending key.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "parry/cell_config.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/cell_hash.hpp"
#include "parry/dome.hpp"
#include "parry/hand_eye_file.hpp"
#include "parry/hsv_color.hpp"
#include "core/toml_text.hpp"

namespace parry {

// Readable names in gtest's failure messages.
void PrintTo(ConfigStatus status, std::ostream* os) { *os << config_status_name(status); }
void PrintTo(FileStatus status, std::ostream* os) { *os << file_status_name(status); }

namespace {

namespace fs = std::filesystem;

// ---- where things are ----

// The repository root: the working directory if it has the board files, else derived from this
// source file's path (tests/unit/cell_config_test.cpp).
std::string repo_root() {
    if (fs::exists("board/sim/cell.toml")) return "";
    fs::path here = fs::path(__FILE__).parent_path().parent_path().parent_path();
    if (!here.empty() && fs::exists(here / "board/sim/cell.toml")) return here.string() + "/";
    return "";
}

class TempDir {
public:
    TempDir() {
        std::string pattern = (fs::temp_directory_path() / "parry-cell-config-XXXXXX").string();
        std::vector<char> buffer(pattern.begin(), pattern.end());
        buffer.push_back('\0');
        const char* made = ::mkdtemp(buffer.data());
        if (made != nullptr) path_ = made;
    }
    ~TempDir() {
        std::error_code ignored;
        if (!path_.empty()) fs::remove_all(path_, ignored);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    [[nodiscard]] const std::string& path() const { return path_; }
    [[nodiscard]] std::string file(const std::string& name) const { return path_ + "/" + name; }

private:
    std::string path_;
};

void write_file(const std::string& path, const std::string& text) {
    fs::create_directories(fs::path(path).parent_path());
    std::ofstream out(path, std::ios::binary);
    out << text;
}

const char* const kUrdfText = "<?xml version=\"1.0\"?>\n<robot name=\"test\"/>\n";

// ---- a cell.toml as data ----

struct Entry {
    std::string key;
    std::string value;  // TOML text
};

struct Section {
    std::string header;  // "" (top level), "[robot]", "[[obstacles]]", ...
    std::vector<Entry> entries;
};

struct Doc {
    std::vector<Section> sections;

    Section& section(const std::string& header, int occurrence = 0) {
        for (Section& s : sections) {
            if (s.header == header && occurrence-- == 0) return s;
        }
        ADD_FAILURE() << "no section " << header;
        static Section none;
        return none;
    }
    void set(const std::string& header, const std::string& key, const std::string& value, int occurrence = 0) {
        Section& s = section(header, occurrence);
        for (Entry& e : s.entries) {
            if (e.key == key) {
                e.value = value;
                return;
            }
        }
        s.entries.push_back({key, value});
    }
    void erase(const std::string& header, const std::string& key, int occurrence = 0) {
        Section& s = section(header, occurrence);
        for (std::size_t i = 0; i < s.entries.size(); ++i) {
            if (s.entries[i].key == key) {
                s.entries.erase(s.entries.begin() + static_cast<std::ptrdiff_t>(i));
                return;
            }
        }
        ADD_FAILURE() << "no key " << key << " in " << header;
    }
    void erase_section(const std::string& header) {
        for (std::size_t i = 0; i < sections.size(); ++i) {
            if (sections[i].header == header) {
                sections.erase(sections.begin() + static_cast<std::ptrdiff_t>(i));
                return;
            }
        }
        ADD_FAILURE() << "no section " << header;
    }

    [[nodiscard]] std::string text() const {
        std::string out;
        for (const Section& s : sections) {
            if (!s.header.empty()) out += "\n" + s.header + "\n";
            for (const Entry& e : s.entries) out += e.key + " = " + e.value + "\n";
        }
        return out;
    }
    // 1-based line of `key` in section `header` in text().
    [[nodiscard]] int line_of(const std::string& header, const std::string& key, int occurrence = 0) const {
        int line = 0;
        for (const Section& s : sections) {
            if (!s.header.empty()) line += 2;
            const bool match = s.header == header && occurrence-- == 0;
            for (const Entry& e : s.entries) {
                ++line;
                if (match && e.key == key) return line;
            }
        }
        return -1;
    }
};

// The dotted path of a section's keys: "[robot.limits]" -> "robot.limits", the n-th
// "[[obstacles]]" -> "obstacles[n]".
std::string section_path(const Doc& doc, std::size_t index) {
    const std::string& h = doc.sections[index].header;
    if (h.empty()) return "";
    if (h.rfind("[[", 0) == 0) {
        const std::string name = h.substr(2, h.size() - 4);
        int n = 0;
        for (std::size_t i = 0; i < index; ++i) n += doc.sections[i].header == h ? 1 : 0;
        return name + "[" + std::to_string(n) + "]";
    }
    return h.substr(1, h.size() - 2);
}

std::string dotted(const std::string& table, const std::string& key) { return table.empty() ? key : table + "." + key; }

// A valid cell, close to board/sim but with one obstacle of each kind and a local URDF.
Doc base_doc() {
    Doc d;
    d.sections.push_back({"", {{"name", "\"test-cell\""}}});
    d.sections.push_back({"[robot]",
                          {{"urdf", "\"robot.urdf\""},
                           {"variant", "\"6/1.2\""},
                           {"inertials", "\"paper-model\""},
                           {"base_xy", "[0.0, 0.0]"},
                           {"base_yaw", "0.0"},
                           {"pedestal_height", "0.45"},
                           {"pedestal_half_xy", "[0.40, 0.30]"},
                           {"home", "[0.0, -0.10, 0.35, 0.0, -0.25, 0.0]"}}});
    d.sections.push_back({"[robot.limits]",
                          {{"lower", "[-3.1416, -1.0995, -4.1015, -3.4906, -2.0071, -6.9813]"},
                           {"upper", "[3.1416, 1.9198, 0.9599, 3.4906, 2.0071, 6.9813]"},
                           {"velocity", "[2.618, 2.7925, 2.967, 5.585, 6.9813, 7.854]"},
                           {"acceleration", "[30.0, 30.0, 30.0, 60.0, 60.0, 60.0]"},
                           {"jerk", "[600.0, 600.0, 600.0, 600.0, 600.0, 600.0]"}}});
    d.sections.push_back({"[robot.drives]",
                          {{"torque", "[800.0, 790.0, 250.0, 30.0, 31.0, 20.0]"},
                           {"torque_at_max_speed", "[0.7, 0.6, 0.5, 0.4, 0.3, 1.0]"},
                           {"viscous", "[15.0, 14.0, 5.0, 0.3, 0.2, 0.1]"},
                           {"coulomb", "[30.0, 29.0, 12.0, 1.5, 1.4, 1.0]"},
                           {"armature", "[4.0, 3.9, 1.5, 0.3, 0.25, 0.2]"},
                           {"servo_bandwidth", "12.5"},
                           {"tracking_limit", "[0.2, 0.3, 0.4, 0.5, 0.6, 0.7]"}}});
    d.sections.push_back({"[shield]", {{"side", "0.30"}, {"thickness", "0.01"}, {"offset", "0.01"}, {"mass", "1.0"}}});
    d.sections.push_back({"[ball]", {{"radius", "0.05"}, {"restitution", "0.65"}, {"friction", "0.55"}}});
    d.sections.push_back({"[protected_object]", {{"center", "[0.10, 0.0, 1.00]"}, {"half", "[0.25, 0.35, 0.45]"}}});
    d.sections.push_back({"[domes]",
                          {{"center", "[0.10, 0.0, 1.00]"},
                           {"inner_half", "[0.30, 0.40, 0.50]"},
                           {"outer_half", "[0.95, 1.05, 0.85]"},
                           {"inner_faces", "[\"+x\", \"+y\", \"-y\", \"+z\"]"},
                           {"outer_faces", "[\"+x\", \"+y\", \"-y\", \"+z\"]"},
                           {"cell_size", "0.25"},
                           {"targets_per_tunnel", "5"}}});
    d.sections.push_back({"[[obstacles]]",
                          {{"kind", "\"cylinder\""},
                           {"name", "\"pole\""},
                           {"foot", "[0.75, 0.45, 0.0]"},
                           {"radius", "0.04"},
                           {"height", "3.0"}}});
    d.sections.push_back({"[[obstacles]]",
                          {{"kind", "\"box\""},
                           {"name", "\"crate\""},
                           {"center", "[-0.60, 0.70, 0.25]"},
                           {"half", "[0.20, 0.20, 0.25]"}}});
    d.sections.push_back({"[collision]", {{"margin", "0.02"}, {"max_joint_step", "0.02"}, {"floor", "true"}}});
    d.sections.push_back({"[planner]", {{"pose_tolerance_position", "0.01"}, {"pose_tolerance_angle", "0.02"}}});
    d.sections.push_back({"[egm]",
                          {{"listen_address", "\"192.168.125.5\""},
                           {"port", "6511"},
                           {"robot_address", "\"192.168.125.1\""},
                           {"lookahead", "0.03"},
                           {"watchdog_cycles", "4"},
                           {"receive_buffer_bytes", "4096"}}});
    d.sections.push_back({"[can]", {{"interface", "\"can1\""}, {"required", "true"}, {"enable_timeout", "0.05"}}});
    d.sections.push_back({"[realtime]",
                          {{"mode", "\"development\""},
                           {"control_priority", "90"},
                           {"perception_priority", "60"},
                           {"control_cpu", "3"},
                           {"perception_cpu", "2"},
                           {"logger_cpu", "-1"},
                           {"cycle_budget", "0.0015"},
                           {"perception_timeout", "0.05"},
                           {"table_check_period", "2.5"}}});
    // Every [camera] key, none at its default; dropping any one of them still loads.
    d.sections.push_back({"[camera]",
                          {{"source", "\"v4l2\""},
                           {"device", "\"/dev/video2\""},
                           {"shm_name", "\"/parry-test-camera\""},
                           {"lockstep", "true"},
                           {"width", "1280"},
                           {"height", "720"},
                           {"fps", "60.0"},
                           {"hsv_lower", "[4.0, 130.0, 80.0]"},
                           {"hsv_upper", "[24.0, 250.0, 255.0]"},
                           {"ball_rgb", "[250.0, 110.0, 10.0]"},
                           {"min_pixels", "20"},
                           {"depth_min", "0.4"},
                           {"depth_max", "12.0"},
                           {"bounds_min", "[-2.0, -6.0, -0.5]"},
                           {"bounds_max", "[12.0, 6.0, 4.0]"},
                           {"exposure", "0.003"},
                           {"capture_latency", "0.025"},
                           {"search_window_px", "40"},
                           {"centroid_sigma_px", "0.4"},
                           {"epipolar_tolerance_px", "2.5"}}});
    d.sections.push_back(
        {"[camera.T_base_camera]", {{"translation", "[0.2, -0.1, 0.4]"}, {"rpy", "[-1.5, 0.1, -1.6]"}}});
    d.sections.push_back({"[camera.sim]", {{"noise", "3.5"}, {"distractors", "9"}}});
    return d;
}

bool is_optional(const std::string& table, const std::string& key) {
    return (table == "robot.drives" && key != "torque") || (table == "ball" && key != "radius") ||
           table == "collision" || table == "planner" || table == "egm" || table == "can" || table == "realtime" ||
           table.rfind("camera", 0) == 0;
}

// ---- loading helpers ----

struct Loaded {
    ConfigStatus status = ConfigStatus::kOk;
    std::string message;
    std::string path;
    CellConfig cell;
};

// Writes `doc` as <dir>/cell.toml next to robot.urdf and loads it.
Loaded load_doc(const TempDir& dir, const Doc& doc) {
    Loaded r;
    r.path = dir.file("cell.toml");
    write_file(r.path, doc.text());
    if (!fs::exists(dir.file("robot.urdf"))) write_file(dir.file("robot.urdf"), kUrdfText);
    ErrorText error;
    r.status = load_cell_config(r.path.c_str(), r.cell, error);
    r.message = error.c_str();
    return r;
}

Loaded load_text(const TempDir& dir, const std::string& text) {
    Loaded r;
    r.path = dir.file("cell.toml");
    write_file(r.path, text);
    if (!fs::exists(dir.file("robot.urdf"))) write_file(dir.file("robot.urdf"), kUrdfText);
    ErrorText error;
    r.status = load_cell_config(r.path.c_str(), r.cell, error);
    r.message = error.c_str();
    return r;
}

bool contains(const std::string& haystack, const std::string& needle) {
    return haystack.find(needle) != std::string::npos;
}

// The message names the file (at its start) and the key.
void expect_rejected(const Loaded& r, ConfigStatus status, const std::string& key, const std::string& what) {
    EXPECT_EQ(r.status, status) << what << ": got " << config_status_name(r.status) << ": " << r.message;
    EXPECT_EQ(r.message.rfind(r.path + ": ", 0), 0u) << what << ": message does not start with the path: " << r.message;
    EXPECT_TRUE(contains(r.message, key)) << what << ": message does not name " << key << ": " << r.message;
}

// One bad value in the base document: `key` = `value` in the `occurrence`-th `header` section
// ("" the top level) is refused with `status`, a message that starts with the path, names `named`,
// gives the line, and (when set) contains `message`.
struct BadValue {
    const char* header;
    int occurrence;
    const char* key;
    const char* value;
    ConfigStatus status;
    const char* named;
    const char* message = nullptr;
};

template <std::size_t N>
void expect_each_rejected(const BadValue (&cases)[N]) {
    for (const BadValue& c : cases) {
        Doc doc = base_doc();
        doc.set(c.header, c.key, c.value, c.occurrence);
        TempDir dir;
        const Loaded r = load_doc(dir, doc);
        const std::string what = std::string(c.header) + " " + c.key + " = " + c.value;
        expect_rejected(r, c.status, c.named, what);
        EXPECT_TRUE(contains(r.message, "(line ")) << what << ": no line number: " << r.message;
        if (c.message != nullptr) {
            EXPECT_TRUE(contains(r.message, c.message)) << what << ": " << r.message;
        }
    }
}

std::string fmt(const char* format, double v) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, format, v);
    return buffer;
}

// A cell.toml for `cell`, every double printed so it reads back bit for bit.
Doc doc_from_config(const CellConfig& c, const std::string& urdf) {
    auto num = [](double v) { return fmt("%.17g", v); };
    auto vec = [&](const double* v, int n) {
        std::string s = "[";
        for (int i = 0; i < n; ++i) s += (i ? ", " : "") + num(v[i]);
        return s + "]";
    };
    auto faces = [](FaceMask m) {
        std::string s = "[";
        bool first = true;
        for (int f = 0; f < kFaceCount; ++f) {
            if ((m & (1u << f)) == 0) continue;
            s += std::string(first ? "" : ", ") + "\"" + face_name(f) + "\"";
            first = false;
        }
        return s + "]";
    };
    auto quoted = [](const char* s) { return std::string("\"") + s + "\""; };
    Doc d;
    d.sections.push_back({"", {{"name", quoted(c.name)}}});
    d.sections.push_back({"[robot]",
                          {{"urdf", quoted(urdf.c_str())},
                           {"variant", quoted(c.robot.variant)},
                           {"inertials", quoted(kInertialSetNames[static_cast<int>(c.robot.inertials)])},
                           {"base_xy", vec(c.robot.base_xy.data(), 2)},
                           {"base_yaw", num(c.robot.base_yaw)},
                           {"pedestal_height", num(c.robot.pedestal_height)},
                           {"pedestal_half_xy", vec(c.robot.pedestal_half_xy.data(), 2)},
                           {"home", vec(c.robot.home.data(), 6)}}});
    d.sections.push_back({"[robot.limits]",
                          {{"lower", vec(c.robot.limits.lower.data(), 6)},
                           {"upper", vec(c.robot.limits.upper.data(), 6)},
                           {"velocity", vec(c.robot.limits.velocity.data(), 6)},
                           {"acceleration", vec(c.robot.limits.acceleration.data(), 6)},
                           {"jerk", vec(c.robot.limits.jerk.data(), 6)}}});
    d.sections.push_back({"[shield]",
                          {{"side", num(c.shield.side)},
                           {"thickness", num(c.shield.thickness)},
                           {"offset", num(c.shield.offset)},
                           {"mass", num(c.shield.mass)}}});
    d.sections.push_back({"[ball]", {{"radius", num(c.ball_radius)}}});
    d.sections.push_back(
        {"[protected_object]",
         {{"center", vec(c.protected_object.center.data(), 3)}, {"half", vec(c.protected_object.half.data(), 3)}}});
    d.sections.push_back({"[domes]",
                          {{"center", vec(c.domes.center.data(), 3)},
                           {"inner_half", vec(c.domes.inner_half.data(), 3)},
                           {"outer_half", vec(c.domes.outer_half.data(), 3)},
                           {"inner_faces", faces(c.domes.inner_faces)},
                           {"outer_faces", faces(c.domes.outer_faces)},
                           {"cell_size", num(c.domes.cell_size)},
                           {"targets_per_tunnel", std::to_string(c.domes.targets_per_tunnel)}}});
    for (int i = 0; i < c.obstacle_count; ++i) {
        const Obstacle& o = c.obstacles[i];
        if (o.kind == ObstacleKind::kCylinder) {
            d.sections.push_back({"[[obstacles]]",
                                  {{"kind", "\"cylinder\""},
                                   {"name", quoted(o.name)},
                                   {"foot", vec(o.center.data(), 3)},
                                   {"radius", num(o.radius)},
                                   {"height", num(o.height)}}});
        } else {
            d.sections.push_back({"[[obstacles]]",
                                  {{"kind", "\"box\""},
                                   {"name", quoted(o.name)},
                                   {"center", vec(o.center.data(), 3)},
                                   {"half", vec(o.half.data(), 3)}}});
        }
    }
    d.sections.push_back({"[collision]",
                          {{"margin", num(c.collision.margin)},
                           {"max_joint_step", num(c.collision.max_joint_step)},
                           {"floor", c.collision.floor ? "true" : "false"}}});
    d.sections.push_back({"[planner]",
                          {{"pose_tolerance_position", num(c.planner.pose_tolerance_position)},
                           {"pose_tolerance_angle", num(c.planner.pose_tolerance_angle)}}});
    d.sections.push_back({"[egm]",
                          {{"listen_address", quoted(c.egm.listen_address)},
                           {"port", std::to_string(c.egm.port)},
                           {"robot_address", quoted(c.egm.robot_address)},
                           {"lookahead", num(c.egm.lookahead)},
                           {"watchdog_cycles", std::to_string(c.egm.watchdog_cycles)},
                           {"receive_buffer_bytes", std::to_string(c.egm.receive_buffer_bytes)}}});
    d.sections.push_back({"[can]",
                          {{"interface", quoted(c.can.interface)},
                           {"required", c.can.required ? "true" : "false"},
                           {"enable_timeout", num(c.can.enable_timeout)}}});
    d.sections.push_back({"[realtime]",
                          {{"mode", c.realtime.mode == RunMode::kDevelopment ? "\"development\"" : "\"production\""},
                           {"control_priority", std::to_string(c.realtime.control_priority)},
                           {"perception_priority", std::to_string(c.realtime.perception_priority)},
                           {"control_cpu", std::to_string(c.realtime.control_cpu)},
                           {"perception_cpu", std::to_string(c.realtime.perception_cpu)},
                           {"logger_cpu", std::to_string(c.realtime.logger_cpu)},
                           {"cycle_budget", num(c.realtime.cycle_budget)},
                           {"perception_timeout", num(c.realtime.perception_timeout)},
                           {"table_check_period", num(c.realtime.table_check_period)}}});
    return d;
}

template <typename A, typename B>
bool same(const A& a, const B& b) {
    return (a.array() == b.array()).all();
}

void expect_same_config(const CellConfig& a, const CellConfig& b) {
    EXPECT_STREQ(a.name, b.name);
    EXPECT_STREQ(a.robot.variant, b.robot.variant);
    EXPECT_EQ(a.robot.inertials, b.robot.inertials);
    EXPECT_TRUE(same(a.robot.base_xy, b.robot.base_xy));
    EXPECT_EQ(a.robot.base_yaw, b.robot.base_yaw);
    EXPECT_EQ(a.robot.pedestal_height, b.robot.pedestal_height);
    EXPECT_TRUE(same(a.robot.pedestal_half_xy, b.robot.pedestal_half_xy));
    EXPECT_TRUE(same(a.robot.home, b.robot.home));
    EXPECT_TRUE(same(a.robot.limits.lower, b.robot.limits.lower));
    EXPECT_TRUE(same(a.robot.limits.upper, b.robot.limits.upper));
    EXPECT_TRUE(same(a.robot.limits.velocity, b.robot.limits.velocity));
    EXPECT_TRUE(same(a.robot.limits.acceleration, b.robot.limits.acceleration));
    EXPECT_TRUE(same(a.robot.limits.jerk, b.robot.limits.jerk));
    EXPECT_EQ(a.shield.side, b.shield.side);
    EXPECT_EQ(a.shield.thickness, b.shield.thickness);
    EXPECT_EQ(a.shield.offset, b.shield.offset);
    EXPECT_EQ(a.shield.mass, b.shield.mass);
    EXPECT_EQ(a.ball_radius, b.ball_radius);
    EXPECT_TRUE(same(a.protected_object.center, b.protected_object.center));
    EXPECT_TRUE(same(a.protected_object.half, b.protected_object.half));
    EXPECT_TRUE(same(a.domes.center, b.domes.center));
    EXPECT_TRUE(same(a.domes.inner_half, b.domes.inner_half));
    EXPECT_TRUE(same(a.domes.outer_half, b.domes.outer_half));
    EXPECT_EQ(a.domes.inner_faces, b.domes.inner_faces);
    EXPECT_EQ(a.domes.outer_faces, b.domes.outer_faces);
    EXPECT_EQ(a.domes.cell_size, b.domes.cell_size);
    EXPECT_EQ(a.domes.targets_per_tunnel, b.domes.targets_per_tunnel);
    ASSERT_EQ(a.obstacle_count, b.obstacle_count);
    for (int i = 0; i < a.obstacle_count; ++i) {
        EXPECT_EQ(a.obstacles[i].kind, b.obstacles[i].kind);
        EXPECT_STREQ(a.obstacles[i].name, b.obstacles[i].name);
        EXPECT_TRUE(same(a.obstacles[i].center, b.obstacles[i].center));
        EXPECT_EQ(a.obstacles[i].radius, b.obstacles[i].radius);
        EXPECT_EQ(a.obstacles[i].height, b.obstacles[i].height);
        EXPECT_TRUE(same(a.obstacles[i].half, b.obstacles[i].half));
    }
    EXPECT_EQ(a.collision.margin, b.collision.margin);
    EXPECT_EQ(a.collision.max_joint_step, b.collision.max_joint_step);
    EXPECT_EQ(a.collision.floor, b.collision.floor);
    EXPECT_EQ(a.planner.pose_tolerance_position, b.planner.pose_tolerance_position);
    EXPECT_EQ(a.planner.pose_tolerance_angle, b.planner.pose_tolerance_angle);
    EXPECT_STREQ(a.egm.listen_address, b.egm.listen_address);
    EXPECT_EQ(a.egm.port, b.egm.port);
    EXPECT_STREQ(a.egm.robot_address, b.egm.robot_address);
    EXPECT_EQ(a.egm.lookahead, b.egm.lookahead);
    EXPECT_EQ(a.egm.watchdog_cycles, b.egm.watchdog_cycles);
    EXPECT_EQ(a.egm.receive_buffer_bytes, b.egm.receive_buffer_bytes);
    EXPECT_STREQ(a.can.interface, b.can.interface);
    EXPECT_EQ(a.can.required, b.can.required);
    EXPECT_EQ(a.can.enable_timeout, b.can.enable_timeout);
    EXPECT_EQ(a.realtime.mode, b.realtime.mode);
    EXPECT_EQ(a.realtime.control_priority, b.realtime.control_priority);
    EXPECT_EQ(a.realtime.perception_priority, b.realtime.perception_priority);
    EXPECT_EQ(a.realtime.control_cpu, b.realtime.control_cpu);
    EXPECT_EQ(a.realtime.perception_cpu, b.realtime.perception_cpu);
    EXPECT_EQ(a.realtime.logger_cpu, b.realtime.logger_cpu);
    EXPECT_EQ(a.realtime.cycle_budget, b.realtime.cycle_budget);
    EXPECT_EQ(a.realtime.perception_timeout, b.realtime.perception_timeout);
    EXPECT_EQ(a.realtime.table_check_period, b.realtime.table_check_period);
}

constexpr FaceMask face_bit(DomeFace f) { return static_cast<FaceMask>(1u << static_cast<int>(f)); }

// ======================================================================================
// The board files
// ======================================================================================

TEST(BoardCellFiles, SimLoadsWithTheDocumentedValues) {
    const std::string path = repo_root() + "board/sim/cell.toml";
    CellConfig c;
    ErrorText error;
    ASSERT_EQ(load_cell_config(path.c_str(), c, error), ConfigStatus::kOk) << error.c_str();
    EXPECT_TRUE(error.empty());

    EXPECT_STREQ(c.name, "sim");
    EXPECT_EQ(std::string(c.robot.urdf_path), repo_root() + "board/sim/../robots/irb1600_6_12.urdf");
    EXPECT_TRUE(fs::exists(c.robot.urdf_path));
    EXPECT_STREQ(c.robot.variant, "6/1.2");
    EXPECT_EQ(c.robot.inertials, InertialSet::kPaperModel);
    EXPECT_EQ(c.robot.base_xy, Eigen::Vector2d(0.0, 0.0));
    EXPECT_EQ(c.robot.base_yaw, 0.0);
    EXPECT_EQ(c.robot.pedestal_height, 0.45);
    EXPECT_EQ(c.robot.pedestal_half_xy, Eigen::Vector2d(0.40, 0.30));
    JointVector home;
    home << 0.0, -0.10, 0.35, 0.0, -0.25, 0.0;
    EXPECT_EQ(c.robot.home, home);
    EXPECT_TRUE(c.robot.limits.contains(c.robot.home));

    // ROS-I 6/1.2 positions and velocities; accelerations and jerks identified on the physical sim.
    JointVector lower, upper, velocity, acceleration, jerk;
    lower << -3.1416, -1.0995, -4.1015, -3.4906, -2.0071, -6.9813;
    upper << 3.1416, 1.9198, 0.9599, 3.4906, 2.0071, 6.9813;
    velocity << 2.618, 2.7925, 2.967, 5.585, 6.9813, 7.854;
    acceleration << 59.85, 46.57, 66.92, 72.76, 86.01, 86.01;
    jerk << 1197.0, 931.3, 1338.0, 1455.0, 1720.0, 1720.0;
    EXPECT_EQ(c.robot.limits.lower, lower);
    EXPECT_EQ(c.robot.limits.upper, upper);
    EXPECT_EQ(c.robot.limits.velocity, velocity);
    EXPECT_EQ(c.robot.limits.acceleration, acceleration);
    EXPECT_EQ(c.robot.limits.jerk, jerk);

    EXPECT_EQ(c.shield.side, 0.30);
    EXPECT_EQ(c.shield.thickness, 0.01);
    EXPECT_EQ(c.shield.offset, 0.01);
    EXPECT_EQ(c.shield.mass, 1.0);
    EXPECT_EQ(c.ball_radius, 0.05);

    EXPECT_EQ(c.protected_object.center, Eigen::Vector3d(0.10, 0.0, 1.00));
    EXPECT_EQ(c.protected_object.half, Eigen::Vector3d(0.25, 0.35, 0.45));
    EXPECT_EQ(c.domes.center, Eigen::Vector3d(0.10, 0.0, 1.00));
    EXPECT_EQ(c.domes.inner_half, Eigen::Vector3d(0.30, 0.40, 0.50));
    EXPECT_EQ(c.domes.outer_half, Eigen::Vector3d(0.95, 1.05, 0.85));
    const FaceMask cut =
        face_bit(DomeFace::kPosX) | face_bit(DomeFace::kPosY) | face_bit(DomeFace::kNegY) | face_bit(DomeFace::kPosZ);
    EXPECT_EQ(c.domes.inner_faces, cut);
    EXPECT_EQ(c.domes.outer_faces, cut);
    EXPECT_EQ(c.domes.cell_size, 0.25);
    EXPECT_EQ(c.domes.targets_per_tunnel, 9);

    ASSERT_EQ(c.obstacle_count, 1);
    const Obstacle& pole = c.obstacles[0];
    EXPECT_EQ(pole.kind, ObstacleKind::kCylinder);
    EXPECT_STREQ(pole.name, "pole");
    EXPECT_EQ(pole.center, Eigen::Vector3d(0.75, 0.45, 0.0));
    EXPECT_EQ(pole.radius, 0.04);
    EXPECT_EQ(pole.height, 3.0);

    EXPECT_EQ(c.collision.margin, 0.02);
    EXPECT_EQ(c.collision.max_joint_step, 0.02);
    EXPECT_TRUE(c.collision.floor);
    EXPECT_EQ(c.planner.pose_tolerance_position, 0.01);
    EXPECT_EQ(c.planner.pose_tolerance_angle, 0.02);

    // The simulated controller runs on the same box: loopback both ways.
    EXPECT_STREQ(c.egm.listen_address, "127.0.0.1");
    EXPECT_STREQ(c.egm.robot_address, "127.0.0.1");
    EXPECT_EQ(c.egm.port, 6510);
    EXPECT_EQ(c.egm.lookahead, 0.02362);  // identified with the limits
    EXPECT_GE(c.egm.receive_buffer_bytes, 2048);
}

TEST(BoardCellFiles, SimPoleSitsBetweenTheDomes) {
    const std::string path = repo_root() + "board/sim/cell.toml";
    CellConfig c;
    ErrorText error;
    ASSERT_EQ(load_cell_config(path.c_str(), c, error), ConfigStatus::kOk) << error.c_str();
    ASSERT_EQ(c.obstacle_count, 1);
    const Obstacle& pole = c.obstacles[0];
    // Horizontal distance from the pole's axis to the inner dome's footprint exceeds its radius
    // (and the pole spans the inner dome's height, so that is the closest approach).
    const Eigen::Vector2d axis = pole.center.head<2>();
    const Eigen::Vector2d lo = (c.domes.center - c.domes.inner_half).head<2>();
    const Eigen::Vector2d hi = (c.domes.center + c.domes.inner_half).head<2>();
    const Eigen::Vector2d nearest = axis.cwiseMax(lo).cwiseMin(hi);
    EXPECT_GT((axis - nearest).norm(), pole.radius + 0.1);
    // Inside the outer dome's footprint, in front of the robot, reaching above the outer dome.
    const Eigen::Vector2d olo = (c.domes.center - c.domes.outer_half).head<2>();
    const Eigen::Vector2d ohi = (c.domes.center + c.domes.outer_half).head<2>();
    EXPECT_TRUE(((axis.array() - pole.radius) > olo.array()).all());
    EXPECT_TRUE(((axis.array() + pole.radius) < ohi.array()).all());
    EXPECT_GT(pole.center.x(), hi.x());
    EXPECT_GT(pole.center.z() + pole.height, c.domes.center.z() + c.domes.outer_half.z());
    // The front face of D_o at the flange's horizontal reach with the shield facing +x.
    EXPECT_NEAR(c.domes.center.x() + c.domes.outer_half.x(), 1.05, 1e-12);
}

TEST(BoardCellFiles, RealCellTemplateLoads) {
    const std::string path = repo_root() + "board/irb1600-zed2i/cell.toml";
    CellConfig c;
    ErrorText error;
    ASSERT_EQ(load_cell_config(path.c_str(), c, error), ConfigStatus::kOk) << error.c_str();
    EXPECT_STREQ(c.name, "irb1600-zed2i");
    EXPECT_STREQ(c.robot.variant, "6/1.2");
    EXPECT_EQ(c.obstacle_count, 0);  // the paper's hardware cell had none
    EXPECT_EQ(c.robot.pedestal_height, 0.45);
    EXPECT_TRUE(c.robot.limits.contains(c.robot.home));
    EXPECT_TRUE(fs::exists(c.robot.urdf_path));
    EXPECT_EQ(c.egm.port, 6510);
    EXPECT_STRNE(c.egm.robot_address, "127.0.0.1");  // a real controller, not the simulation
}

TEST(BoardCellFiles, BoardFilesRoundTrip) {
    for (const char* board : {"board/sim/cell.toml", "board/irb1600-zed2i/cell.toml"}) {
        SCOPED_TRACE(board);
        const std::string path = repo_root() + board;
        CellConfig original;
        ErrorText error;
        ASSERT_EQ(load_cell_config(path.c_str(), original, error), ConfigStatus::kOk) << error.c_str();
        TempDir dir;
        write_file(dir.file("robot.urdf"), kUrdfText);
        const Loaded again = load_doc(dir, doc_from_config(original, "robot.urdf"));
        ASSERT_EQ(again.status, ConfigStatus::kOk) << again.message;
        expect_same_config(original, again.cell);
        EXPECT_EQ(std::string(again.cell.robot.urdf_path), dir.file("robot.urdf"));
    }
}

// ======================================================================================
// Valid variants
// ======================================================================================

TEST(CellConfigLoad, BaseDocumentLoadsAndRoundTrips) {
    TempDir dir;
    const Loaded first = load_doc(dir, base_doc());
    ASSERT_EQ(first.status, ConfigStatus::kOk) << first.message;
    EXPECT_TRUE(first.message.empty());
    ASSERT_EQ(first.cell.obstacle_count, 2);
    EXPECT_EQ(first.cell.obstacles[1].kind, ObstacleKind::kBox);
    EXPECT_EQ(first.cell.obstacles[1].center, Eigen::Vector3d(-0.60, 0.70, 0.25));
    EXPECT_EQ(first.cell.obstacles[1].half, Eigen::Vector3d(0.20, 0.20, 0.25));

    TempDir dir2;
    const Loaded second = load_doc(dir2, doc_from_config(first.cell, "robot.urdf"));
    ASSERT_EQ(second.status, ConfigStatus::kOk) << second.message;
    expect_same_config(first.cell, second.cell);
}

TEST(CellConfigLoad, OptionalKeysTakeTheirDefaults) {
    TempDir dir;
    Doc doc = base_doc();
    doc.erase_section("[collision]");
    doc.erase_section("[planner]");
    doc.erase_section("[[obstacles]]");
    doc.erase_section("[[obstacles]]");
    const Loaded r = load_doc(dir, doc);
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    const CollisionConfig collision;
    const PlannerConfig planner;
    EXPECT_EQ(r.cell.collision.margin, collision.margin);
    EXPECT_EQ(r.cell.collision.max_joint_step, collision.max_joint_step);
    EXPECT_EQ(r.cell.collision.floor, collision.floor);
    EXPECT_EQ(r.cell.planner.pose_tolerance_position, planner.pose_tolerance_position);
    EXPECT_EQ(r.cell.planner.pose_tolerance_angle, planner.pose_tolerance_angle);
    EXPECT_EQ(r.cell.obstacle_count, 0);
}

TEST(CellConfigLoad, IntegersAreAcceptedAsNumbers) {
    TempDir dir;
    Doc doc = base_doc();
    doc.set("[robot]", "base_yaw", "0");
    doc.set("[robot]", "base_xy", "[1, -2]");
    doc.set("[shield]", "mass", "2");
    const Loaded r = load_doc(dir, doc);
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    EXPECT_EQ(r.cell.robot.base_xy, Eigen::Vector2d(1.0, -2.0));
    EXPECT_EQ(r.cell.shield.mass, 2.0);
}

TEST(CellConfigLoad, AnUnknownSectionIsRefused) {
    TempDir dir;
    Doc doc = base_doc();
    doc.sections.push_back({"[lidar]", {{"rate", "10"}}});
    const Loaded r = load_doc(dir, doc);
    EXPECT_NE(r.status, ConfigStatus::kOk);
    EXPECT_NE(r.message.find("lidar"), std::string::npos) << r.message;
}

TEST(CellConfigLoad, CanAndRealtimeKeysAreRead) {
    TempDir dir;
    const Loaded r = load_doc(dir, base_doc());
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    EXPECT_STREQ(r.cell.can.interface, "can1");
    EXPECT_TRUE(r.cell.can.required);
    EXPECT_EQ(r.cell.can.enable_timeout, 0.05);
    EXPECT_EQ(r.cell.realtime.mode, RunMode::kDevelopment);
    EXPECT_EQ(r.cell.realtime.control_priority, 90);
    EXPECT_EQ(r.cell.realtime.perception_priority, 60);
    EXPECT_EQ(r.cell.realtime.control_cpu, 3);
    EXPECT_EQ(r.cell.realtime.perception_cpu, 2);
    EXPECT_EQ(r.cell.realtime.logger_cpu, -1);
    EXPECT_EQ(r.cell.realtime.cycle_budget, 0.0015);
    EXPECT_EQ(r.cell.realtime.perception_timeout, 0.05);
    EXPECT_EQ(r.cell.realtime.table_check_period, 2.5);

    Doc doc = base_doc();
    doc.erase_section("[can]");
    doc.erase_section("[realtime]");
    TempDir dir2;
    const Loaded defaults = load_doc(dir2, doc);
    ASSERT_EQ(defaults.status, ConfigStatus::kOk) << defaults.message;
    EXPECT_STREQ(defaults.cell.can.interface, "can0");
    EXPECT_FALSE(defaults.cell.can.required);
    EXPECT_EQ(defaults.cell.realtime.mode, RunMode::kProduction);
    EXPECT_EQ(defaults.cell.realtime.control_cpu, -1);

    doc = base_doc();
    doc.set("[can]", "interface", "\"unix:/run/parry/test-bus\"");
    TempDir dir3;
    const Loaded test_bus = load_doc(dir3, doc);
    ASSERT_EQ(test_bus.status, ConfigStatus::kOk) << test_bus.message;
    EXPECT_STREQ(test_bus.cell.can.interface, "unix:/run/parry/test-bus");
}

TEST(CellConfigLoad, CanAndRealtimeValuesAreChecked) {
    constexpr ConfigStatus R = ConfigStatus::kOutOfRange;
    const BadValue cases[] = {
        {"[can]", 0, "interface", "\"\"", R, "can.interface", "can.interface = \"\" is not an interface name"},
        {"[can]", 0, "interface", "\"a-much-too-long-name\"", R, "can.interface",
         "can.interface = \"a-much-too-long-name\" is not an interface name"},
        {"[can]", 0, "interface", "\"unix:\"", R, "can.interface",
         "can.interface = \"unix:\" is not an interface name"},
        {"[can]", 0, "enable_timeout", "5", R, "can.enable_timeout", "can.enable_timeout = 5 is out of range"},
        {"[can]", 0, "bitrate", "500000", ConfigStatus::kUnknownKey, "can.bitrate"},
        {"[realtime]", 0, "mode", "\"fast\"", R, "realtime.mode",
         "realtime.mode = \"fast\" is not allowed: allowed values are \"production\", \"development\""},
        {"[realtime]", 0, "control_priority", "0", R, "realtime.control_priority", "= 0 is out of range"},
        {"[realtime]", 0, "perception_priority", "100", R, "realtime.perception_priority", "= 100 is out of range"},
        {"[realtime]", 0, "control_cpu", "-2", R, "realtime.control_cpu", "= -2 is out of range"},
        {"[realtime]", 0, "cycle_budget", "0.005", R, "realtime.cycle_budget", "= 0.005 is out of range"},
        {"[realtime]", 0, "cycle_budget", "0", R, "realtime.cycle_budget", "= 0 is out of range"},
        {"[realtime]", 0, "perception_timeout", "-0.1", R, "realtime.perception_timeout", "= -0.1 is out of range"},
    };
    expect_each_rejected(cases);
}

TEST(CellConfigLoad, CameraKeysAreRead) {
    TempDir dir;
    const Loaded r = load_doc(dir, base_doc());
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    const CameraConfig& c = r.cell.camera;
    EXPECT_EQ(c.source, CameraSourceKind::kV4l2);
    EXPECT_STREQ(c.device, "/dev/video2");
    EXPECT_STREQ(c.shm_name, "/parry-test-camera");
    EXPECT_TRUE(c.lockstep);
    EXPECT_EQ(c.width, 1280);
    EXPECT_EQ(c.height, 720);
    EXPECT_EQ(c.fps, 60.0);
    EXPECT_EQ(c.calibration_format, CalibrationFormat::kNominal);
    EXPECT_EQ(c.hsv_lower[0], 4.0);
    EXPECT_EQ(c.hsv_upper[1], 250.0);
    EXPECT_EQ(c.ball_rgb[2], 10.0);
    EXPECT_EQ(c.min_pixels, 20);
    EXPECT_EQ(c.depth_min, 0.4);
    EXPECT_EQ(c.depth_max, 12.0);
    EXPECT_EQ(c.bounds_min, Eigen::Vector3d(-2.0, -6.0, -0.5));
    EXPECT_EQ(c.bounds_max, Eigen::Vector3d(12.0, 6.0, 4.0));
    EXPECT_EQ(c.exposure, 0.003);
    EXPECT_EQ(c.capture_latency, 0.025);
    EXPECT_EQ(c.search_window_px, 40);
    EXPECT_EQ(c.centroid_sigma_px, 0.4);
    EXPECT_EQ(c.epipolar_tolerance_px, 2.5);
    EXPECT_EQ(c.base_camera_translation, Eigen::Vector3d(0.2, -0.1, 0.4));
    EXPECT_EQ(c.base_camera_rpy, Eigen::Vector3d(-1.5, 0.1, -1.6));
    EXPECT_EQ(c.sim_noise, 3.5);
    EXPECT_EQ(c.sim_distractors, 9);
    // T_base_camera is Rz(yaw) Ry(pitch) Rx(roll), the URDF convention.
    const Eigen::Matrix3d expected =
        (Eigen::AngleAxisd(-1.6, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(-1.5, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    EXPECT_LT((c.T_base_camera().linear() - expected).norm(), 1e-12);
    EXPECT_EQ(c.T_base_camera().translation(), Eigen::Vector3d(0.2, -0.1, 0.4));
}

TEST(CellConfigLoad, CameraDefaultsAndFiles) {
    const CameraConfig defaults;
    {  // no [camera] at all
        TempDir dir;
        Doc doc = base_doc();
        doc.erase_section("[camera]");
        doc.erase_section("[camera.T_base_camera]");
        doc.erase_section("[camera.sim]");
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_EQ(r.cell.camera.source, defaults.source);
        EXPECT_EQ(r.cell.camera.width, defaults.width);
        EXPECT_EQ(r.cell.camera.min_pixels, defaults.min_pixels);
        EXPECT_EQ(r.cell.camera.base_camera_rpy, defaults.base_camera_rpy);
    }
    // The default mount looks along base +x with image x = -y, image y = -z.
    const Eigen::Matrix3d R = defaults.T_base_camera().linear();
    EXPECT_LT((R.col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
    EXPECT_LT((R.col(0) + Eigen::Vector3d::UnitY()).norm(), 1e-12);
    EXPECT_LT((R.col(1) + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
    // The default colour is inside the default band.
    double hsv[3];
    rgb_to_opencv_hsv(defaults.ball_rgb, hsv);
    EXPECT_TRUE(hsv_in_band(hsv, defaults.hsv_lower, defaults.hsv_upper));
    {  // files resolve against the cell's folder; the format follows the extension unless given
        TempDir dir;
        Doc doc = base_doc();
        doc.set("[camera]", "source", "\"replay\"");
        doc.set("[camera]", "replay_path", "\"rec/throw.rec\"");
        doc.set("[camera]", "calibration", "\"SN123.conf\"");
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_EQ(r.cell.camera.source, CameraSourceKind::kReplay);
        EXPECT_EQ(std::string(r.cell.camera.replay_path), dir.file("rec/throw.rec"));
        EXPECT_EQ(std::string(r.cell.camera.calibration_path), dir.file("SN123.conf"));
        EXPECT_EQ(r.cell.camera.calibration_format, CalibrationFormat::kZedConf);
    }
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.set("[camera]", "calibration", "\"/abs/stereo.yml\"");
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_STREQ(r.cell.camera.calibration_path, "/abs/stereo.yml");
        EXPECT_EQ(r.cell.camera.calibration_format, CalibrationFormat::kOpenCvYaml);
    }
    {  // a hue band that wraps through red
        TempDir dir;
        Doc doc = base_doc();
        doc.set("[camera]", "hsv_lower", "[170.0, 130.0, 80.0]");
        doc.set("[camera]", "hsv_upper", "[8.0, 255.0, 255.0]");
        doc.set("[camera]", "ball_rgb", "[240.0, 20.0, 30.0]");
        const Loaded r = load_doc(dir, doc);
        EXPECT_EQ(r.status, ConfigStatus::kOk) << r.message;
    }
}

TEST(CellConfigBroken, CameraCrossChecks) {
    const BadValue cases[] = {
        {"[camera]", 0, "source", "\"usb\"", ConfigStatus::kOutOfRange, "camera.source"},
        {"[camera]", 0, "calibration_format", "\"matlab\"", ConfigStatus::kOutOfRange, "camera.calibration_format"},
        {"[camera]", 0, "calibration_format", "\"zed-conf\"", ConfigStatus::kInconsistent, "camera.calibration"},
        {"[camera]", 0, "calibration", "\"calib.txt\"", ConfigStatus::kInconsistent, "camera.calibration"},
        {"[camera]", 0, "calibration", "\"\"", ConfigStatus::kOutOfRange, "camera.calibration"},
        {"[camera]", 0, "source", "\"replay\"", ConfigStatus::kInconsistent, "camera.replay_path"},
        {"[camera]", 0, "width", "641", ConfigStatus::kOutOfRange, "camera.width"},
        {"[camera]", 0, "width", "8", ConfigStatus::kOutOfRange, "camera.width"},
        {"[camera]", 0, "depth_max", "0.3", ConfigStatus::kInconsistent, "camera.depth_max"},
        {"[camera]", 0, "bounds_max", "[12.0, -7.0, 4.0]", ConfigStatus::kInconsistent, "camera.bounds_max[1]"},
        {"[camera]", 0, "hsv_upper", "[24.0, 100.0, 255.0]", ConfigStatus::kInconsistent, "camera.hsv_upper[1]"},
        {"[camera]", 0, "hsv_lower", "[181.0, 130.0, 80.0]", ConfigStatus::kOutOfRange, "camera.hsv_lower[0]"},
        {"[camera]", 0, "ball_rgb", "[20.0, 110.0, 250.0]", ConfigStatus::kInconsistent, "camera.ball_rgb"},
        {"[camera]", 0, "ball_rgb", "[256.0, 110.0, 10.0]", ConfigStatus::kOutOfRange, "camera.ball_rgb[0]"},
        {"[camera]", 0, "shm_name", "\"\"", ConfigStatus::kOutOfRange, "camera.shm_name"},
        {"[camera]", 0, "exposure", "0.0", ConfigStatus::kOutOfRange, "camera.exposure"},
        {"[camera]", 0, "min_pixels", "0", ConfigStatus::kOutOfRange, "camera.min_pixels"},
    };
    expect_each_rejected(cases);
    {  // a table's key given a plain value
        TempDir dir;
        Doc doc = base_doc();
        doc.erase_section("[camera.T_base_camera]");
        doc.set("[camera]", "T_base_camera", "5");
        expect_rejected(load_doc(dir, doc), ConfigStatus::kWrongType, "camera.T_base_camera", "T_base_camera = 5");
    }
    {  // degrees in the mount
        TempDir dir;
        Doc doc = base_doc();
        doc.set("[camera.T_base_camera]", "rpy", "[-90.0, 0.0, -90.0]");
        expect_rejected(load_doc(dir, doc), ConfigStatus::kOutOfRange, "camera.T_base_camera.rpy[0]", "rpy in degrees");
    }
}

TEST(CellConfigLoad, EgmKeysAreRead) {
    TempDir dir;
    const Loaded r = load_doc(dir, base_doc());
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    EXPECT_STREQ(r.cell.egm.listen_address, "192.168.125.5");
    EXPECT_EQ(r.cell.egm.port, 6511);
    EXPECT_STREQ(r.cell.egm.robot_address, "192.168.125.1");
    EXPECT_EQ(r.cell.egm.lookahead, 0.03);
    EXPECT_EQ(r.cell.egm.watchdog_cycles, 4);
    EXPECT_EQ(r.cell.egm.receive_buffer_bytes, 4096);

    // Edges of every range, and "every interface" for the listen address.
    TempDir dir2;
    Doc doc = base_doc();
    doc.set("[egm]", "listen_address", "\"0.0.0.0\"");
    doc.set("[egm]", "port", "65535");
    doc.set("[egm]", "robot_address", "\"255.255.255.254\"");
    doc.set("[egm]", "lookahead", "0");
    doc.set("[egm]", "watchdog_cycles", "250");
    doc.set("[egm]", "receive_buffer_bytes", "65536");
    const Loaded edges = load_doc(dir2, doc);
    ASSERT_EQ(edges.status, ConfigStatus::kOk) << edges.message;
    EXPECT_STREQ(edges.cell.egm.listen_address, "0.0.0.0");
    EXPECT_EQ(edges.cell.egm.port, 65535);
    EXPECT_EQ(edges.cell.egm.lookahead, 0.0);
    EXPECT_EQ(edges.cell.egm.watchdog_cycles, 250);
    EXPECT_EQ(edges.cell.egm.receive_buffer_bytes, 65536);
}

TEST(CellConfigLoad, DrivesAreReadAndOptional) {
    TempDir dir;
    const Loaded r = load_doc(dir, base_doc());
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    const DriveConfig& d = r.cell.robot.drives;
    EXPECT_TRUE(d.present);
    EXPECT_EQ(d.torque, (JointVector() << 800.0, 790.0, 250.0, 30.0, 31.0, 20.0).finished());
    EXPECT_EQ(d.torque_at_max_speed, (JointVector() << 0.7, 0.6, 0.5, 0.4, 0.3, 1.0).finished());
    EXPECT_EQ(d.viscous, (JointVector() << 15.0, 14.0, 5.0, 0.3, 0.2, 0.1).finished());
    EXPECT_EQ(d.coulomb, (JointVector() << 30.0, 29.0, 12.0, 1.5, 1.4, 1.0).finished());
    EXPECT_EQ(d.armature, (JointVector() << 4.0, 3.9, 1.5, 0.3, 0.25, 0.2).finished());
    EXPECT_EQ(d.servo_bandwidth, 12.5);
    EXPECT_EQ(d.tracking_limit, (JointVector() << 0.2, 0.3, 0.4, 0.5, 0.6, 0.7).finished());
    const DriveConfig defaults;
    {  // no section: no drives
        TempDir dir2;
        Doc doc = base_doc();
        doc.erase_section("[robot.drives]");
        const Loaded none = load_doc(dir2, doc);
        ASSERT_EQ(none.status, ConfigStatus::kOk) << none.message;
        EXPECT_FALSE(none.cell.robot.drives.present);
    }
    {  // torque alone: the rest at the defaults
        TempDir dir2;
        Doc doc = base_doc();
        doc.section("[robot.drives]").entries.resize(1);
        const Loaded torque_only = load_doc(dir2, doc);
        ASSERT_EQ(torque_only.status, ConfigStatus::kOk) << torque_only.message;
        EXPECT_TRUE(torque_only.cell.robot.drives.present);
        EXPECT_EQ(torque_only.cell.robot.drives.torque[1], 790.0);
        EXPECT_EQ(torque_only.cell.robot.drives.coulomb, defaults.coulomb);
        EXPECT_EQ(torque_only.cell.robot.drives.armature, defaults.armature);
        EXPECT_EQ(torque_only.cell.robot.drives.tracking_limit, defaults.tracking_limit);
        EXPECT_EQ(torque_only.cell.robot.drives.servo_bandwidth, defaults.servo_bandwidth);
    }
    {  // a zero torque limit holds nothing: refused
        TempDir dir2;
        Doc doc = base_doc();
        doc.set("[robot.drives]", "torque", "[800.0, 0.0, 250.0, 30.0, 31.0, 20.0]");
        expect_rejected(load_doc(dir2, doc), ConfigStatus::kOutOfRange, "robot.drives.torque[1]", "torque 0");
    }
}

TEST(CellConfigLoad, BallRestitutionAndFrictionAreReadAndOptional) {
    TempDir dir;
    const Loaded r = load_doc(dir, base_doc());
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    EXPECT_EQ(r.cell.ball_contact.restitution, 0.65);
    EXPECT_EQ(r.cell.ball_contact.friction, 0.55);
    TempDir dir2;
    Doc doc = base_doc();
    doc.section("[ball]").entries.resize(1);
    const Loaded radius_only = load_doc(dir2, doc);
    ASSERT_EQ(radius_only.status, ConfigStatus::kOk) << radius_only.message;
    const BallContactConfig defaults;
    EXPECT_EQ(radius_only.cell.ball_contact.restitution, defaults.restitution);
    EXPECT_EQ(radius_only.cell.ball_contact.friction, defaults.friction);
    EXPECT_EQ(defaults.restitution, 0.7);  // board/README.md
    EXPECT_EQ(defaults.friction, 0.6);
}

TEST(CellConfigLoad, EgmSectionAndKeysAreOptional) {
    const EgmConfig defaults;
    EXPECT_EQ(defaults.port, 6510);
    EXPECT_EQ(defaults.lookahead, 0.020);  // the controller's lag, egm.md §2.2
    EXPECT_GE(defaults.receive_buffer_bytes, 2048);
    EXPECT_GE(defaults.watchdog_cycles, 1);
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.erase_section("[egm]");
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_STREQ(r.cell.egm.listen_address, defaults.listen_address);
        EXPECT_EQ(r.cell.egm.port, defaults.port);
        EXPECT_STREQ(r.cell.egm.robot_address, defaults.robot_address);
        EXPECT_EQ(r.cell.egm.lookahead, defaults.lookahead);
        EXPECT_EQ(r.cell.egm.watchdog_cycles, defaults.watchdog_cycles);
        EXPECT_EQ(r.cell.egm.receive_buffer_bytes, defaults.receive_buffer_bytes);
    }
    {  // an empty [egm] is all defaults too
        TempDir dir;
        Doc doc = base_doc();
        doc.section("[egm]").entries.clear();
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_EQ(r.cell.egm.port, defaults.port);
        EXPECT_EQ(r.cell.egm.watchdog_cycles, defaults.watchdog_cycles);
    }
    {  // keys given one by one keep the others at their defaults
        TempDir dir;
        Doc doc = base_doc();
        doc.section("[egm]").entries.clear();
        doc.set("[egm]", "watchdog_cycles", "7");
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_EQ(r.cell.egm.watchdog_cycles, 7);
        EXPECT_EQ(r.cell.egm.port, defaults.port);
        EXPECT_STREQ(r.cell.egm.robot_address, defaults.robot_address);
    }
}

TEST(CellConfigLoad, ObstaclesUpToTheCapacity) {
    TempDir dir;
    Doc doc = base_doc();
    for (int i = 2; i < kMaxObstacles; ++i) {
        doc.sections.push_back({"[[obstacles]]",
                                {{"kind", "\"cylinder\""},
                                 {"name", "\"post-" + std::to_string(i) + "\""},
                                 {"foot", "[-0.8, " + std::to_string(-1.0 + 0.1 * i) + ", 0.0]"},
                                 {"radius", "0.02"},
                                 {"height", "1.0"}}});
    }
    const Loaded r = load_doc(dir, doc);
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    EXPECT_EQ(r.cell.obstacle_count, kMaxObstacles);
    EXPECT_STREQ(r.cell.obstacles[kMaxObstacles - 1].name, "post-15");
}

TEST(CellConfigLoad, UrdfIsResolvedRelativeToTheCellFolder) {
    TempDir dir;
    write_file(dir.file("board/robots/arm.urdf"), kUrdfText);
    Doc doc = base_doc();
    doc.set("[robot]", "urdf", "\"../robots/arm.urdf\"");
    const std::string path = dir.file("board/mine/cell.toml");
    write_file(path, doc.text());
    CellConfig c;
    ErrorText error;
    ASSERT_EQ(load_cell_config(path.c_str(), c, error), ConfigStatus::kOk) << error.c_str();
    EXPECT_EQ(std::string(c.robot.urdf_path), dir.file("board/mine/../robots/arm.urdf"));

    // An absolute path is kept as it is.
    doc.set("[robot]", "urdf", "\"" + dir.file("board/robots/arm.urdf") + "\"");
    write_file(path, doc.text());
    ASSERT_EQ(load_cell_config(path.c_str(), c, error), ConfigStatus::kOk) << error.c_str();
    EXPECT_EQ(std::string(c.robot.urdf_path), dir.file("board/robots/arm.urdf"));

    // A cell.toml named without a folder: the URDF is relative to the working directory.
    write_file(dir.file("board/mine/robot.urdf"), kUrdfText);
    doc.set("[robot]", "urdf", "\"robot.urdf\"");
    write_file(path, doc.text());
    const fs::path previous = fs::current_path();
    fs::current_path(dir.file("board/mine"));
    const ConfigStatus status = load_cell_config("cell.toml", c, error);
    fs::current_path(previous);
    ASSERT_EQ(status, ConfigStatus::kOk) << error.c_str();
    EXPECT_STREQ(c.robot.urdf_path, "robot.urdf");
}

TEST(CellConfigLoad, FailureLeavesTheOutputUntouched) {
    TempDir dir;
    Doc doc = base_doc();
    doc.set("[domes]", "cell_size", "0.4");
    write_file(dir.file("robot.urdf"), kUrdfText);
    write_file(dir.file("cell.toml"), doc.text());
    CellConfig c;
    std::snprintf(c.name, sizeof c.name, "%s", "untouched");
    c.ball_radius = 1.25;
    ErrorText error;
    EXPECT_EQ(load_cell_config(dir.file("cell.toml").c_str(), c, error), ConfigStatus::kOutOfRange);
    EXPECT_STREQ(c.name, "untouched");
    EXPECT_EQ(c.ball_radius, 1.25);
}

// ======================================================================================
// Broken variants, generated
// ======================================================================================

TEST(CellConfigBroken, EveryRequiredKeyMissingInTurn) {
    const Doc base = base_doc();
    int checked = 0;
    for (std::size_t s = 0; s < base.sections.size(); ++s) {
        const std::string table = section_path(base, s);
        for (std::size_t e = 0; e < base.sections[s].entries.size(); ++e) {
            Doc doc = base;
            const std::string key = doc.sections[s].entries[e].key;
            doc.sections[s].entries.erase(doc.sections[s].entries.begin() + static_cast<std::ptrdiff_t>(e));
            TempDir dir;
            const Loaded r = load_doc(dir, doc);
            const std::string full = dotted(table, key);
            if (is_optional(table, key)) {
                EXPECT_EQ(r.status, ConfigStatus::kOk) << full << " is optional: " << r.message;
                continue;
            }
            expect_rejected(r, ConfigStatus::kMissingKey, "missing required key " + full, "without " + full);
            ++checked;
        }
    }
    EXPECT_GE(checked, 30);
}

TEST(CellConfigBroken, EveryRequiredSectionMissingInTurn) {
    for (const char* section : {"[shield]", "[ball]", "[protected_object]", "[domes]", "[robot.limits]"}) {
        Doc doc = base_doc();
        doc.erase_section(section);
        TempDir dir;
        const std::string header = section;
        const std::string key = header.substr(1, header.size() - 2);
        expect_rejected(load_doc(dir, doc), ConfigStatus::kMissingKey, "missing required key " + key, header);
    }
    Doc doc = base_doc();
    doc.erase_section("[robot]");
    doc.erase_section("[robot.limits]");
    TempDir dir;
    expect_rejected(load_doc(dir, doc), ConfigStatus::kMissingKey, "missing required key robot", "[robot]");
}

// A value of another type than the key's.
std::string wrong_type_for(const std::string& key, const std::string& value) {
    if (key == "targets_per_tunnel") return "5.5";  // integer key: a float is wrong
    if (value.front() == '"') return "42";
    if (value.front() == '[') return "\"oops\"";
    if (value == "true" || value == "false") return "\"yes\"";
    return "\"1.0\"";
}

TEST(CellConfigBroken, EveryKeyWithTheWrongType) {
    const Doc base = base_doc();
    for (std::size_t s = 0; s < base.sections.size(); ++s) {
        const std::string table = section_path(base, s);
        for (std::size_t e = 0; e < base.sections[s].entries.size(); ++e) {
            Doc doc = base;
            Entry& entry = doc.sections[s].entries[e];
            entry.value = wrong_type_for(entry.key, entry.value);
            const std::string full = dotted(table, entry.key);
            TempDir dir;
            const Loaded r = load_doc(dir, doc);
            // A kind or enumerated value given as a number is a type error too.
            expect_rejected(r, ConfigStatus::kWrongType, full, full + " = " + entry.value);
            int occurrence = 0;
            for (std::size_t i = 0; i < s; ++i) occurrence += doc.sections[i].header == doc.sections[s].header ? 1 : 0;
            const int line = doc.line_of(doc.sections[s].header, entry.key, occurrence);
            EXPECT_TRUE(contains(r.message, "(line " + std::to_string(line) + ")")) << r.message;
        }
    }
}

TEST(CellConfigBroken, ArrayElementsWithTheWrongTypeOrCount) {
    const Doc base = base_doc();
    for (std::size_t s = 0; s < base.sections.size(); ++s) {
        const std::string table = section_path(base, s);
        for (std::size_t e = 0; e < base.sections[s].entries.size(); ++e) {
            const Entry& original = base.sections[s].entries[e];
            if (original.value.front() != '[') continue;
            const std::string full = dotted(table, original.key);
            const bool is_faces = original.key.find("faces") != std::string::npos;
            {  // element 0 of the wrong type
                Doc doc = base;
                std::string& v = doc.sections[s].entries[e].value;
                const std::size_t comma = v.find(',');
                v = std::string("[") + (is_faces ? "42" : "\"x\"") + v.substr(comma);
                TempDir dir;
                expect_rejected(load_doc(dir, doc), ConfigStatus::kWrongType, full + "[0]", full + " = " + v);
            }
            if (is_faces) continue;  // any non-empty length is fine for faces
            {                        // one element too few
                Doc doc = base;
                std::string& v = doc.sections[s].entries[e].value;
                v = v.substr(0, v.rfind(',')) + "]";
                TempDir dir;
                const Loaded r = load_doc(dir, doc);
                expect_rejected(r, ConfigStatus::kWrongType, full, full + " = " + v);
                EXPECT_TRUE(contains(r.message, "must have exactly")) << r.message;
            }
            {  // one too many
                Doc doc = base;
                std::string& v = doc.sections[s].entries[e].value;
                v = v.substr(0, v.size() - 1) + ", 0.0]";
                TempDir dir;
                expect_rejected(load_doc(dir, doc), ConfigStatus::kWrongType, full, full + " = " + v);
            }
        }
    }
}

TEST(CellConfigBroken, UnknownKeyInEveryTable) {
    const Doc base = base_doc();
    for (std::size_t s = 0; s < base.sections.size(); ++s) {
        Doc doc = base;
        doc.sections[s].entries.push_back({"bogus_key", "1"});
        const std::string full = dotted(section_path(base, s), "bogus_key");
        TempDir dir;
        const Loaded r = load_doc(dir, doc);
        expect_rejected(r, ConfigStatus::kUnknownKey, "unknown key " + full, full);
        EXPECT_TRUE(contains(r.message, "takes")) << r.message;  // and says what is allowed
    }
}

TEST(CellConfigBroken, TyposAreUnknownKeysNotMissingOnes) {
    TempDir dir;
    Doc doc = base_doc();
    doc.erase("[domes]", "cell_size");
    doc.set("[domes]", "cell_sise", "0.25");
    const Loaded r = load_doc(dir, doc);
    expect_rejected(r, ConfigStatus::kUnknownKey, "unknown key domes.cell_sise", "typo");
    EXPECT_TRUE(contains(r.message, "cell_size")) << r.message;  // the allowed keys are listed
    EXPECT_TRUE(contains(r.message, "(line " + std::to_string(doc.line_of("[domes]", "cell_sise")) + ")")) << r.message;

    TempDir dir2;
    Doc unknown_section = base_doc();
    unknown_section.sections.push_back({"[camra]", {{"serial", "1"}}});
    expect_rejected(load_doc(dir2, unknown_section), ConfigStatus::kUnknownKey, "unknown key camra", "section");

    // A cylinder does not take a box's keys and the other way round.
    TempDir dir3;
    Doc cylinder_with_half = base_doc();
    cylinder_with_half.set("[[obstacles]]", "half", "[0.1, 0.1, 0.1]", 0);
    expect_rejected(load_doc(dir3, cylinder_with_half), ConfigStatus::kUnknownKey, "unknown key obstacles[0].half",
                    "cylinder.half");
    TempDir dir4;
    Doc box_with_radius = base_doc();
    box_with_radius.set("[[obstacles]]", "radius", "0.1", 1);
    expect_rejected(load_doc(dir4, box_with_radius), ConfigStatus::kUnknownKey, "unknown key obstacles[1].radius",
                    "box.radius");
}

TEST(CellConfigBroken, OutOfRangeValues) {
    constexpr ConfigStatus R = ConfigStatus::kOutOfRange;
    constexpr ConfigStatus I = ConfigStatus::kInconsistent;
    const BadValue cases[] = {
        {"", 0, "name", "\"\"", R, "name"},
        {"", 0, "name", "\"has space\"", R, "name"},
        {"", 0, "name", "\"a-name-that-is-far-too-long-for-the-sixty-four-byte-buffer-of-the-cell\"", R, "name"},
        {"[robot]", 0, "variant", "\"6/1.3\"", R, "robot.variant"},
        {"[robot]", 0, "inertials", "\"guessed\"", R, "robot.inertials"},
        {"[robot]", 0, "urdf", "\"\"", R, "robot.urdf"},
        {"[robot]", 0, "base_xy", "[1000.0, 0.0]", R, "robot.base_xy[0]"},
        {"[robot]", 0, "base_xy", "[0.0, -101.0]", R, "robot.base_xy[1]"},
        {"[robot]", 0, "base_yaw", "3.5", R, "robot.base_yaw"},
        {"[robot]", 0, "base_yaw", "-3.5", R, "robot.base_yaw"},
        {"[robot]", 0, "base_yaw", "90.0", R, "robot.base_yaw"},  // degrees
        {"[robot]", 0, "base_yaw", "inf", R, "robot.base_yaw"},
        {"[robot]", 0, "base_yaw", "nan", R, "robot.base_yaw"},
        {"[robot]", 0, "pedestal_height", "-0.1", R, "robot.pedestal_height"},
        {"[robot]", 0, "pedestal_height", "3.5", R, "robot.pedestal_height"},
        {"[robot]", 0, "pedestal_half_xy", "[-0.1, 0.3]", R, "robot.pedestal_half_xy[0]"},
        {"[robot]", 0, "pedestal_half_xy", "[0.4, 2.5]", R, "robot.pedestal_half_xy[1]"},
        {"[robot]", 0, "pedestal_half_xy", "[0.4, 0.0]", I, "robot.pedestal_half_xy[1]"},
        {"[robot]", 0, "home", "[0.0, -0.10, 0.35, 0.0, -0.25, 7.5]", R, "robot.home[5]"},  // beyond J6 limit
        {"[robot]", 0, "home", "[0.0, -1.2, 0.35, 0.0, -0.25, 0.0]", R, "robot.home[1]"},   // beyond J2 limit
        {"[robot]", 0, "home", "[0.0, 0.0, 1.0, 0.0, -0.25, 0.0]", R, "robot.home[2]"},     // beyond J3 limit
        {"[robot]", 0, "home", "[90.0, 0.0, 0.0, 0.0, 0.0, 0.0]", R, "robot.home[0]"},      // degrees
        {"[robot.limits]", 0, "lower", "[-3.1416, -1.0995, -4.1015, -3.4906, -2.0071, -400.0]", R,
         "robot.limits.lower[5]"},
        {"[robot.limits]", 0, "upper", "[180.0, 1.9198, 0.9599, 3.4906, 2.0071, 6.9813]", R, "robot.limits.upper[0]"},
        {"[robot.limits]", 0, "lower", "[-3.1416, 2.0, -4.1015, -3.4906, -2.0071, -6.9813]", I,
         "robot.limits.upper[1]"},  // lower > upper
        {"[robot.limits]", 0, "upper", "[3.1416, 1.9198, -4.1015, 3.4906, 2.0071, 6.9813]", I,
         "robot.limits.upper[2]"},  // lower == upper
        {"[robot.limits]", 0, "velocity", "[2.618, 2.7925, -1.0, 5.585, 6.9813, 7.854]", R, "robot.limits.velocity[2]"},
        {"[robot.limits]", 0, "velocity", "[2.618, 2.7925, 2.967, 0.0, 6.9813, 7.854]", R, "robot.limits.velocity[3]"},
        {"[robot.limits]", 0, "velocity", "[150.0, 2.7925, 2.967, 5.585, 6.9813, 7.854]", R,
         "robot.limits.velocity[0]"},  // deg/s
        {"[robot.limits]", 0, "acceleration", "[30.0, 30.0, 30.0, 60.0, 0.0, 60.0]", R, "robot.limits.acceleration[4]"},
        {"[robot.limits]", 0, "acceleration", "[30.0, 30.0, 30.0, 60.0, 60.0, 2000.0]", R,
         "robot.limits.acceleration[5]"},
        {"[robot.limits]", 0, "jerk", "[-600.0, 600.0, 600.0, 600.0, 600.0, 600.0]", R, "robot.limits.jerk[0]"},
        {"[robot.limits]", 0, "jerk", "[600.0, 600.0, 600.0, 600.0, 600.0, 1e6]", R, "robot.limits.jerk[5]"},
        {"[shield]", 0, "side", "0.0", R, "shield.side"},
        {"[shield]", 0, "side", "-0.3", R, "shield.side"},
        {"[shield]", 0, "side", "1.5", R, "shield.side"},
        {"[shield]", 0, "thickness", "0.0", R, "shield.thickness"},
        {"[shield]", 0, "thickness", "0.2", R, "shield.thickness"},
        {"[shield]", 0, "offset", "-0.01", R, "shield.offset"},
        {"[shield]", 0, "offset", "0.6", R, "shield.offset"},
        {"[shield]", 0, "mass", "0.0", R, "shield.mass"},
        {"[shield]", 0, "mass", "11.0", R, "shield.mass"},
        {"[ball]", 0, "radius", "0.0", R, "ball.radius"},
        {"[ball]", 0, "radius", "0.6", R, "ball.radius"},
        {"[ball]", 0, "restitution", "0.1", R, "ball.restitution"},
        {"[ball]", 0, "restitution", "1.2", R, "ball.restitution"},
        {"[ball]", 0, "friction", "-0.1", R, "ball.friction"},
        {"[ball]", 0, "friction", "2.5", R, "ball.friction"},
        {"[protected_object]", 0, "center", "[0.1, 0.0, 1000.0]", R, "protected_object.center[2]"},
        {"[protected_object]", 0, "half", "[0.0, 0.35, 0.45]", R, "protected_object.half[0]"},
        {"[protected_object]", 0, "half", "[0.25, 0.45, 0.45]", I, "protected_object.half[1]"},  // sticks out of D_i
        {"[protected_object]", 0, "center", "[0.10, 0.0, 0.90]", I, "protected_object.half[2]"},
        {"[domes]", 0, "center", "[-200.0, 0.0, 1.0]", R, "domes.center[0]"},
        {"[domes]", 0, "inner_half", "[0.30, -0.40, 0.50]", R, "domes.inner_half[1]"},
        {"[domes]", 0, "outer_half", "[0.95, 1.05, 11.0]", R, "domes.outer_half[2]"},
        {"[domes]", 0, "inner_half", "[0.95, 0.40, 0.50]", I, "domes.inner_half[0]"},  // == outer: not strictly inside
        {"[domes]", 0, "outer_half", "[0.95, 1.05, 0.45]", I, "domes.inner_half[2]"},  // outer smaller than inner
        {"[domes]", 0, "inner_faces", "[\"+x\", \"+w\"]", R, "domes.inner_faces[1]"},
        {"[domes]", 0, "outer_faces", "[\"x\"]", R, "domes.outer_faces[0]"},
        {"[domes]", 0, "inner_faces", "[]", R, "domes.inner_faces"},
        {"[domes]", 0, "outer_faces", "[\"+x\", \"-z\", \"+x\"]", R, "domes.outer_faces[2]"},
        {"[domes]", 0, "cell_size", "-0.25", R, "domes.cell_size"},
        {"[domes]", 0, "cell_size", "0.0", R, "domes.cell_size"},
        {"[domes]", 0, "cell_size", "0.30", R, "domes.cell_size"},  // == shield side
        {"[domes]", 0, "cell_size", "0.4", R, "domes.cell_size"},
        {"[domes]", 0, "cell_size", "nan", R, "domes.cell_size"},
        {"[domes]", 0, "targets_per_tunnel", "0", R, "domes.targets_per_tunnel"},
        {"[domes]", 0, "targets_per_tunnel", "-3", R, "domes.targets_per_tunnel"},
        {"[domes]", 0, "targets_per_tunnel", "65", R, "domes.targets_per_tunnel"},
        {"[[obstacles]]", 0, "kind", "\"sphere\"", R, "obstacles[0].kind"},
        {"[[obstacles]]", 0, "name", "\"\"", R, "obstacles[0].name"},
        {"[[obstacles]]", 0, "name", "\"pink pole\"", R, "obstacles[0].name"},
        {"[[obstacles]]", 1, "name", "\"pole\"", I, "obstacles[1].name"},  // duplicate
        {"[[obstacles]]", 0, "foot", "[0.75, 0.45, 1000.0]", R, "obstacles[0].foot[2]"},
        {"[[obstacles]]", 0, "radius", "0.0", R, "obstacles[0].radius"},
        {"[[obstacles]]", 0, "radius", "-0.04", R, "obstacles[0].radius"},
        {"[[obstacles]]", 0, "radius", "11.0", R, "obstacles[0].radius"},
        {"[[obstacles]]", 0, "height", "0.0", R, "obstacles[0].height"},
        {"[[obstacles]]", 0, "height", "101.0", R, "obstacles[0].height"},
        {"[[obstacles]]", 1, "center", "[-0.6, 0.7, -500.0]", R, "obstacles[1].center[2]"},
        {"[[obstacles]]", 1, "half", "[0.2, 0.0, 0.25]", R, "obstacles[1].half[1]"},
        {"[[obstacles]]", 1, "half", "[0.2, 0.2, 51.0]", R, "obstacles[1].half[2]"},
        {"[collision]", 0, "margin", "-0.01", R, "collision.margin"},
        {"[collision]", 0, "margin", "0.3", R, "collision.margin"},
        {"[collision]", 0, "max_joint_step", "0.0", R, "collision.max_joint_step"},
        {"[collision]", 0, "max_joint_step", "0.5", R, "collision.max_joint_step"},
        {"[planner]", 0, "pose_tolerance_position", "0.0", R, "planner.pose_tolerance_position"},
        {"[planner]", 0, "pose_tolerance_position", "0.2", R, "planner.pose_tolerance_position"},
        {"[planner]", 0, "pose_tolerance_angle", "0.0", R, "planner.pose_tolerance_angle"},
        {"[planner]", 0, "pose_tolerance_angle", "1.0", R, "planner.pose_tolerance_angle"},
        {"[egm]", 0, "port", "0", R, "egm.port"},
        {"[egm]", 0, "port", "65536", R, "egm.port"},
        {"[egm]", 0, "port", "-1", R, "egm.port"},
        {"[egm]", 0, "listen_address", "\"\"", R, "egm.listen_address"},
        {"[egm]", 0, "listen_address", "\"localhost\"", R, "egm.listen_address"},
        {"[egm]", 0, "listen_address", "\"255.255.255.255\"", R, "egm.listen_address"},
        {"[egm]", 0, "listen_address", "\"239.1.2.3\"", R, "egm.listen_address"},
        {"[egm]", 0, "robot_address", "\"0.0.0.0\"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"192.168.125\"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"192.168.125.1.7\"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"192.168.125.256\"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"192.168.125.01\"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"192.168.125.1 \"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"192.168..1\"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"::1\"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"224.0.0.1\"", R, "egm.robot_address"},
        {"[egm]", 0, "robot_address", "\"255.255.255.255\"", R, "egm.robot_address"},
        {"[egm]", 0, "lookahead", "-0.001", R, "egm.lookahead"},
        {"[egm]", 0, "lookahead", "0.21", R, "egm.lookahead"},
        {"[egm]", 0, "lookahead", "20.0", R, "egm.lookahead"},  // ms written as s
        {"[egm]", 0, "lookahead", "nan", R, "egm.lookahead"},
        {"[egm]", 0, "watchdog_cycles", "0", R, "egm.watchdog_cycles"},
        {"[egm]", 0, "watchdog_cycles", "251", R, "egm.watchdog_cycles"},
        {"[egm]", 0, "receive_buffer_bytes", "1024", R, "egm.receive_buffer_bytes"},
        {"[egm]", 0, "receive_buffer_bytes", "2047", R, "egm.receive_buffer_bytes"},
        {"[egm]", 0, "receive_buffer_bytes", "65537", R, "egm.receive_buffer_bytes"},
    };
    expect_each_rejected(cases);
}

TEST(CellConfigBroken, EveryNumericKeyHasARange) {
    // Independently of the hand-written cases: a huge value in every number (or every element of
    // every numeric array) is rejected, naming the key (or element).
    const Doc base = base_doc();
    for (std::size_t s = 0; s < base.sections.size(); ++s) {
        const std::string table = section_path(base, s);
        for (std::size_t e = 0; e < base.sections[s].entries.size(); ++e) {
            const Entry& original = base.sections[s].entries[e];
            const char first = original.value.front();
            const std::string full = dotted(table, original.key);
            if (first == '[' && original.value[1] != '"') {
                const std::size_t n =
                    static_cast<std::size_t>(std::count(original.value.begin(), original.value.end(), ',') + 1);
                for (std::size_t i = 0; i < n; ++i) {
                    Doc doc = base;
                    std::string v = "[";
                    for (std::size_t j = 0; j < n; ++j) v += (j ? ", " : "") + std::string(j == i ? "1e9" : "0.1");
                    doc.sections[s].entries[e].value = v + "]";
                    TempDir dir;
                    const Loaded r = load_doc(dir, doc);
                    expect_rejected(r, ConfigStatus::kOutOfRange, full + "[" + std::to_string(i) + "]",
                                    full + "[" + std::to_string(i) + "] = 1e9");
                }
            } else if (first != '"' && first != '[' && original.value != "true" && original.value != "false") {
                const bool integral = original.value.find('.') == std::string::npos;
                for (const char* bad : integral ? std::vector<const char*>{"1000000000", "-1000000000"}
                                                : std::vector<const char*>{"1e9", "-1e9"}) {
                    Doc doc = base;
                    doc.sections[s].entries[e].value = bad;
                    TempDir dir;
                    const Loaded r = load_doc(dir, doc);
                    expect_rejected(r, ConfigStatus::kOutOfRange, full, full + " = " + bad);
                }
            }
        }
    }
}

TEST(CellConfigBroken, CellSizeMessageIsExact) {
    TempDir dir;
    Doc doc = base_doc();
    doc.set("[domes]", "cell_size", "0.4");
    const Loaded r = load_doc(dir, doc);
    const std::string expected = r.path +
                                 ": domes.cell_size = 0.4 is out of range: must be > 0 and < shield.side (0.3) (line " +
                                 std::to_string(doc.line_of("[domes]", "cell_size")) + ")";
    EXPECT_EQ(r.message, expected);
    EXPECT_EQ(r.status, ConfigStatus::kOutOfRange);
}

TEST(CellConfigBroken, TooManyObstacles) {
    Doc doc = base_doc();
    for (int i = 2; i <= kMaxObstacles; ++i) {
        doc.sections.push_back({"[[obstacles]]",
                                {{"kind", "\"cylinder\""},
                                 {"name", "\"post-" + std::to_string(i) + "\""},
                                 {"foot", "[-0.8, 0.0, 0.0]"},
                                 {"radius", "0.02"},
                                 {"height", "1.0"}}});
    }
    TempDir dir;
    const Loaded r = load_doc(dir, doc);
    expect_rejected(r, ConfigStatus::kOutOfRange, "obstacles has 17 entries", "17 obstacles");
    EXPECT_TRUE(contains(r.message, "at most 16")) << r.message;
}

TEST(CellConfigBroken, WrongShapesOfSections) {
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.erase_section("[[obstacles]]");
        doc.erase_section("[[obstacles]]");
        doc.sections.push_back({"[obstacles]", {{"kind", "\"cylinder\""}}});
        expect_rejected(load_doc(dir, doc), ConfigStatus::kWrongType, "obstacles", "obstacles as a table");
    }
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.erase_section("[shield]");
        doc.section("").entries.push_back({"shield", "0.3"});
        expect_rejected(load_doc(dir, doc), ConfigStatus::kWrongType, "shield", "shield as a number");
    }
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.erase_section("[egm]");
        doc.section("").entries.push_back({"egm", "5"});
        expect_rejected(load_doc(dir, doc), ConfigStatus::kWrongType, "egm", "egm as a number");
    }
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.section("").entries.push_back({"obstacles", "[1, 2]"});
        doc.erase_section("[[obstacles]]");
        doc.erase_section("[[obstacles]]");
        expect_rejected(load_doc(dir, doc), ConfigStatus::kWrongType, "obstacles[0]", "obstacles of numbers");
    }
}

TEST(CellConfigBroken, UnreadableUrdf) {
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.set("[robot]", "urdf", "\"missing.urdf\"");
        const Loaded r = load_doc(dir, doc);
        expect_rejected(r, ConfigStatus::kUrdfError, "robot.urdf", "missing urdf");
        EXPECT_TRUE(contains(r.message, dir.file("missing.urdf"))) << r.message;  // the resolved path
        EXPECT_TRUE(contains(r.message, std::strerror(ENOENT))) << r.message;
    }
    {
        TempDir dir;
        fs::create_directories(dir.file("adir"));
        Doc doc = base_doc();
        doc.set("[robot]", "urdf", "\"adir\"");
        expect_rejected(load_doc(dir, doc), ConfigStatus::kUrdfError, "robot.urdf", "directory as urdf");
    }
    {
        TempDir dir;
        write_file(dir.file("empty.urdf"), "");
        Doc doc = base_doc();
        doc.set("[robot]", "urdf", "\"empty.urdf\"");
        const Loaded r = load_doc(dir, doc);
        expect_rejected(r, ConfigStatus::kUrdfError, "robot.urdf", "empty urdf");
        EXPECT_TRUE(contains(r.message, "empty")) << r.message;
    }
    {
        TempDir dir;
        write_file(dir.file("huge.urdf"), std::string(kMaxUrdfBytes + 1, 'x'));
        Doc doc = base_doc();
        doc.set("[robot]", "urdf", "\"huge.urdf\"");
        expect_rejected(load_doc(dir, doc), ConfigStatus::kUrdfError, "robot.urdf", "huge urdf");
    }
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.set("[robot]", "urdf", "\"" + std::string(300, 'a') + ".urdf\"");
        expect_rejected(load_doc(dir, doc), ConfigStatus::kOutOfRange, "robot.urdf", "long urdf path");
    }
}

TEST(CellConfigBroken, SyntaxErrorsComeWithLineAndColumn) {
    const std::string good = base_doc().text();
    const int lines = static_cast<int>(std::count(good.begin(), good.end(), '\n'));
    {
        TempDir dir;
        const Loaded r = load_text(dir, good + "this is not toml\n");
        expect_rejected(r, ConfigStatus::kSyntaxError, "line " + std::to_string(lines + 1), "garbage line");
        EXPECT_TRUE(contains(r.message, "column")) << r.message;
    }
    {
        TempDir dir;
        const Loaded r = load_text(dir, good + "[shield]\nside = 0.3\n");  // table defined twice
        expect_rejected(r, ConfigStatus::kSyntaxError, "line " + std::to_string(lines + 1), "redefined table");
    }
    {
        TempDir dir;
        Doc doc = base_doc();
        doc.set("[domes]", "cell_size", "0.25.0");
        const Loaded r = load_doc(dir, doc);
        expect_rejected(r, ConfigStatus::kSyntaxError, "line " + std::to_string(doc.line_of("[domes]", "cell_size")),
                        "bad number");
    }
}

TEST(CellConfigBroken, MissingOrEmptyFile) {
    TempDir dir;
    const std::string path = dir.file("nope/cell.toml");
    CellConfig c;
    ErrorText error;
    EXPECT_EQ(load_cell_config(path.c_str(), c, error), ConfigStatus::kFileError);
    EXPECT_EQ(std::string(error.c_str()).rfind(path + ": ", 0), 0u) << error.c_str();

    const Loaded empty = load_text(dir, "");
    expect_rejected(empty, ConfigStatus::kMissingKey, "missing required key name", "empty file");

    EXPECT_EQ(load_cell_config(dir.path().c_str(), c, error), ConfigStatus::kFileError) << error.c_str();
}

// ======================================================================================
// cell_hash
// ======================================================================================

CellConfig load_or_die(const std::string& path) {
    CellConfig c;
    ErrorText error;
    EXPECT_EQ(load_cell_config(path.c_str(), c, error), ConfigStatus::kOk) << error.c_str();
    return c;
}

std::vector<unsigned char> urdf_bytes() {
    const std::string text = kUrdfText;
    return std::vector<unsigned char>(text.begin(), text.end());
}

TEST(CellHash, SameConfigSameHash) {
    TempDir a, b;
    const Loaded first = load_doc(a, base_doc());
    const Loaded second = load_doc(b, base_doc());
    ASSERT_EQ(first.status, ConfigStatus::kOk) << first.message;
    const auto bytes = urdf_bytes();
    EXPECT_EQ(cell_hash(first.cell, bytes.data(), bytes.size()), cell_hash(second.cell, bytes.data(), bytes.size()));
    EXPECT_EQ(cell_hash(first.cell, bytes.data(), bytes.size()), cell_hash(first.cell, bytes.data(), bytes.size()));
}

TEST(CellHash, TextNamesAndOnlineSectionsDoNotCount) {
    const auto bytes = urdf_bytes();
    TempDir a;
    const Loaded base = load_doc(a, base_doc());
    ASSERT_EQ(base.status, ConfigStatus::kOk) << base.message;
    const std::uint64_t h = cell_hash(base.cell, bytes.data(), bytes.size());

    // Comments, blank lines, re-ordered keys and sections, other spellings of the same numbers.
    {
        Doc doc = base_doc();
        std::reverse(doc.section("[domes]").entries.begin(), doc.section("[domes]").entries.end());
        std::swap(doc.sections[3], doc.sections[4]);  // [shield] <-> [ball]
        doc.set("[shield]", "side", "3.0e-1");
        doc.set("[robot]", "base_yaw", "-0.0");
        doc.set("[shield]", "mass", "1");
        std::string text = "# a comment\n\n" + doc.text();
        std::size_t at = 0;
        while ((at = text.find("\n[", at)) != std::string::npos) {
            text.insert(at + 1, "# section comment\n");
            at += 20;
        }
        TempDir dir;
        const Loaded r = load_text(dir, text);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_EQ(cell_hash(r.cell, bytes.data(), bytes.size()), h);
    }
    // Names and the URDF's path.
    {
        Doc doc = base_doc();
        doc.set("", "name", "\"renamed\"");
        doc.set("[[obstacles]]", "name", "\"pink-pole\"", 0);
        doc.set("[[obstacles]]", "name", "\"crate-2\"", 1);
        TempDir dir;
        write_file(dir.file("elsewhere/arm.urdf"), kUrdfText);
        doc.set("[robot]", "urdf", "\"elsewhere/arm.urdf\"");
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_EQ(cell_hash(r.cell, bytes.data(), bytes.size()), h);
    }
    // The reserved section, a [camera] value, [egm] left out entirely, the ball's bounce (the
    // simulator's alone).
    {
        Doc doc = base_doc();
        doc.erase_section("[egm]");
        doc.set("[ball]", "restitution", "0.9");
        doc.set("[ball]", "friction", "0.1");
        doc.set("[camera]", "fps", "30");
        doc.set("[can]", "interface", "\"can7\"");
        doc.set("[realtime]", "cycle_budget", "0.001");
        TempDir dir;
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_EQ(cell_hash(r.cell, bytes.data(), bytes.size()), h);
    }
    // Values an obstacle's kind does not use.
    {
        CellConfig c = base.cell;
        c.obstacles[0].half = Eigen::Vector3d(1, 2, 3);  // a cylinder has no half extents
        c.obstacles[1].radius = 7.0;                     // a box has no radius
        c.obstacles[5].radius = 9.0;                     // beyond obstacle_count
        EXPECT_EQ(cell_hash(c, bytes.data(), bytes.size()), h);
    }
}

TEST(CellHash, EgmSettingsDoNotCount) {
    // [egm] is an online setting (cell_hash.hpp): retuning the link must never invalidate a table.
    const auto bytes = urdf_bytes();
    TempDir a;
    const Loaded base = load_doc(a, base_doc());
    ASSERT_EQ(base.status, ConfigStatus::kOk) << base.message;
    const std::uint64_t h = cell_hash(base.cell, bytes.data(), bytes.size());
    const Entry changes[] = {{"listen_address", "\"0.0.0.0\""}, {"port", "6599"},
                             {"robot_address", "\"10.0.0.2\""}, {"lookahead", "0.011"},
                             {"watchdog_cycles", "9"},          {"receive_buffer_bytes", "8192"}};
    Doc all = base_doc();
    for (const Entry& change : changes) {
        Doc doc = base_doc();
        doc.set("[egm]", change.key, change.value);
        all.set("[egm]", change.key, change.value);
        TempDir dir;
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << change.key << ": " << r.message;
        EXPECT_EQ(cell_hash(r.cell, bytes.data(), bytes.size()), h) << "egm." << change.key;
    }
    TempDir dir;
    const Loaded r = load_doc(dir, all);
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    EXPECT_STREQ(r.cell.egm.robot_address, "10.0.0.2");
    EXPECT_EQ(cell_hash(r.cell, bytes.data(), bytes.size()), h);
    // And in memory, every field at once.
    CellConfig c = base.cell;
    c.egm = EgmConfig{};
    c.egm.port = 1;
    c.egm.lookahead = 0.2;
    c.egm.watchdog_cycles = 250;
    c.egm.receive_buffer_bytes = 65536;
    std::snprintf(c.egm.robot_address, sizeof c.egm.robot_address, "%s", "1.2.3.4");
    EXPECT_EQ(cell_hash(c, bytes.data(), bytes.size()), h);
}

TEST(CellHash, CameraSettingsDoNotCount) {
    // [camera] is an online setting (cell_hash.hpp) like [egm].
    const auto bytes = urdf_bytes();
    TempDir a;
    const Loaded base = load_doc(a, base_doc());
    ASSERT_EQ(base.status, ConfigStatus::kOk) << base.message;
    const std::uint64_t h = cell_hash(base.cell, bytes.data(), bytes.size());
    Doc doc = base_doc();
    doc.erase_section("[camera]");
    doc.erase_section("[camera.T_base_camera]");
    doc.erase_section("[camera.sim]");
    TempDir dir;
    const Loaded r = load_doc(dir, doc);
    ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
    EXPECT_EQ(cell_hash(r.cell, bytes.data(), bytes.size()), h);
    CellConfig c = base.cell;
    c.camera.width = 2208;
    c.camera.base_camera_translation.x() += 1.0;
    c.camera.hsv_lower[0] = 90.0;
    c.camera.depth_max = 99.0;
    c.camera.source = CameraSourceKind::kShm;
    EXPECT_EQ(cell_hash(c, bytes.data(), bytes.size()), h);
}

TEST(CellHash, EveryGeometryValueCounts) {
    const auto bytes = urdf_bytes();
    TempDir dir;
    const Loaded base = load_doc(dir, base_doc());
    ASSERT_EQ(base.status, ConfigStatus::kOk) << base.message;
    const CellConfig& b = base.cell;
    const std::uint64_t h = cell_hash(b, bytes.data(), bytes.size());

    std::vector<std::pair<std::string, std::function<void(CellConfig&)>>> edits;
    auto vec_edits = [&](const std::string& name, auto member) {
        CellConfig probe = b;
        const Eigen::Index n = member(probe).size();
        for (Eigen::Index i = 0; i < n; ++i) {
            edits.push_back(
                {name + "[" + std::to_string(i) + "]", [member, i](CellConfig& c) { member(c)[i] += 1e-9; }});
        }
    };
    auto scalar = [&](const std::string& name, std::function<void(CellConfig&)> edit) {
        edits.push_back({name, edit});
    };

    scalar("robot.variant", [](CellConfig& c) { std::snprintf(c.robot.variant, sizeof c.robot.variant, "10/1.2"); });
    scalar("robot.inertials", [](CellConfig& c) { c.robot.inertials = InertialSet::kEstimate250; });
    vec_edits("robot.base_xy", [](CellConfig& c) -> Eigen::Vector2d& { return c.robot.base_xy; });
    scalar("robot.base_yaw", [](CellConfig& c) { c.robot.base_yaw += 1e-9; });
    scalar("robot.pedestal_height", [](CellConfig& c) { c.robot.pedestal_height += 1e-9; });
    vec_edits("robot.pedestal_half_xy", [](CellConfig& c) -> Eigen::Vector2d& { return c.robot.pedestal_half_xy; });
    vec_edits("robot.home", [](CellConfig& c) -> JointVector& { return c.robot.home; });
    vec_edits("robot.limits.lower", [](CellConfig& c) -> JointVector& { return c.robot.limits.lower; });
    vec_edits("robot.limits.upper", [](CellConfig& c) -> JointVector& { return c.robot.limits.upper; });
    vec_edits("robot.limits.velocity", [](CellConfig& c) -> JointVector& { return c.robot.limits.velocity; });
    vec_edits("robot.limits.acceleration", [](CellConfig& c) -> JointVector& { return c.robot.limits.acceleration; });
    vec_edits("robot.limits.jerk", [](CellConfig& c) -> JointVector& { return c.robot.limits.jerk; });
    scalar("shield.side", [](CellConfig& c) { c.shield.side += 1e-9; });
    scalar("shield.thickness", [](CellConfig& c) { c.shield.thickness += 1e-9; });
    scalar("shield.offset", [](CellConfig& c) { c.shield.offset += 1e-9; });
    scalar("shield.mass", [](CellConfig& c) { c.shield.mass += 1e-9; });
    scalar("ball.radius", [](CellConfig& c) { c.ball_radius += 1e-9; });
    vec_edits("protected_object.center", [](CellConfig& c) -> Eigen::Vector3d& { return c.protected_object.center; });
    vec_edits("protected_object.half", [](CellConfig& c) -> Eigen::Vector3d& { return c.protected_object.half; });
    vec_edits("domes.center", [](CellConfig& c) -> Eigen::Vector3d& { return c.domes.center; });
    vec_edits("domes.inner_half", [](CellConfig& c) -> Eigen::Vector3d& { return c.domes.inner_half; });
    vec_edits("domes.outer_half", [](CellConfig& c) -> Eigen::Vector3d& { return c.domes.outer_half; });
    for (int f = 0; f < kFaceCount; ++f) {
        scalar("domes.inner_faces bit " + std::to_string(f),
               [f](CellConfig& c) { c.domes.inner_faces = static_cast<FaceMask>(c.domes.inner_faces ^ (1u << f)); });
        scalar("domes.outer_faces bit " + std::to_string(f),
               [f](CellConfig& c) { c.domes.outer_faces = static_cast<FaceMask>(c.domes.outer_faces ^ (1u << f)); });
    }
    scalar("domes.cell_size", [](CellConfig& c) { c.domes.cell_size += 1e-9; });
    scalar("domes.targets_per_tunnel", [](CellConfig& c) { c.domes.targets_per_tunnel += 1; });
    scalar("obstacle count", [](CellConfig& c) { c.obstacle_count -= 1; });
    scalar("obstacles[0].kind", [](CellConfig& c) { c.obstacles[0].kind = ObstacleKind::kBox; });
    vec_edits("obstacles[0].foot", [](CellConfig& c) -> Eigen::Vector3d& { return c.obstacles[0].center; });
    scalar("obstacles[0].radius", [](CellConfig& c) { c.obstacles[0].radius += 1e-9; });
    scalar("obstacles[0].height", [](CellConfig& c) { c.obstacles[0].height += 1e-9; });
    vec_edits("obstacles[1].center", [](CellConfig& c) -> Eigen::Vector3d& { return c.obstacles[1].center; });
    vec_edits("obstacles[1].half", [](CellConfig& c) -> Eigen::Vector3d& { return c.obstacles[1].half; });
    scalar("obstacle order", [](CellConfig& c) { std::swap(c.obstacles[0], c.obstacles[1]); });
    scalar("collision.margin", [](CellConfig& c) { c.collision.margin += 1e-9; });
    scalar("collision.self_margin", [](CellConfig& c) { c.collision.self_margin += 1e-9; });
    scalar("planner.max_duration", [](CellConfig& c) { c.planner.max_duration += 1e-9; });
    scalar("collision.max_joint_step", [](CellConfig& c) { c.collision.max_joint_step += 1e-9; });
    scalar("collision.floor", [](CellConfig& c) { c.collision.floor = !c.collision.floor; });
    scalar("planner.pose_tolerance_position", [](CellConfig& c) { c.planner.pose_tolerance_position += 1e-9; });
    scalar("planner.pose_tolerance_angle", [](CellConfig& c) { c.planner.pose_tolerance_angle += 1e-9; });

    EXPECT_GE(edits.size(), 80u);
    std::vector<std::uint64_t> seen{h};
    for (const auto& [name, edit] : edits) {
        CellConfig c = b;
        edit(c);
        const std::uint64_t changed = cell_hash(c, bytes.data(), bytes.size());
        EXPECT_NE(changed, h) << name << " does not change the hash";
        seen.push_back(changed);
    }
    std::sort(seen.begin(), seen.end());
    EXPECT_EQ(std::unique(seen.begin(), seen.end()), seen.end()) << "two different edits collide";

    // The URDF's bytes count, every one of them, and so does its length.
    std::vector<unsigned char> other = bytes;
    for (std::size_t i = 0; i < other.size(); ++i) {
        other[i] ^= 1u;
        EXPECT_NE(cell_hash(b, other.data(), other.size()), h) << "URDF byte " << i;
        other[i] ^= 1u;
    }
    EXPECT_NE(cell_hash(b, bytes.data(), bytes.size() - 1), h);
    EXPECT_NE(cell_hash(b, nullptr, 0), h);
}

TEST(CellHash, ChangingTheFileChangesTheHash) {
    const auto bytes = urdf_bytes();
    TempDir a;
    const Loaded base = load_doc(a, base_doc());
    ASSERT_EQ(base.status, ConfigStatus::kOk) << base.message;
    const std::uint64_t h = cell_hash(base.cell, bytes.data(), bytes.size());
    const struct {
        const char* header;
        int occurrence;
        const char* key;
        const char* value;
    } edits[] = {
        {"[robot]", 0, "pedestal_height", "0.46"},
        {"[robot]", 0, "home", "[0.0, -0.10, 0.36, 0.0, -0.25, 0.0]"},
        {"[robot.limits]", 0, "acceleration", "[30.0, 30.0, 30.0, 60.0, 60.0, 61.0]"},
        {"[domes]", 0, "outer_faces", "[\"+x\", \"+y\", \"-y\"]"},
        {"[domes]", 0, "cell_size", "0.2"},
        {"[[obstacles]]", 0, "foot", "[0.75, 0.46, 0.0]"},
        {"[collision]", 0, "margin", "0.03"},
    };
    for (const auto& e : edits) {
        Doc doc = base_doc();
        doc.set(e.header, e.key, e.value, e.occurrence);
        TempDir dir;
        const Loaded r = load_doc(dir, doc);
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_NE(cell_hash(r.cell, bytes.data(), bytes.size()), h) << e.key;
    }
}

TEST(CellHash, BoardFilesHashWithTheirUrdf) {
    const CellConfig sim = load_or_die(repo_root() + "board/sim/cell.toml");
    const CellConfig real = load_or_die(repo_root() + "board/irb1600-zed2i/cell.toml");
    static unsigned char scratch[kMaxUrdfBytes];
    std::uint64_t hs = 0;
    std::uint64_t hr = 0;
    ASSERT_EQ(cell_hash_from_urdf_file(sim, scratch, sizeof scratch, hs), FileStatus::kOk);
    ASSERT_EQ(cell_hash_from_urdf_file(real, scratch, sizeof scratch, hr), FileStatus::kOk);
    EXPECT_NE(hs, hr);  // different obstacles and margins
    std::size_t size = 0;
    ASSERT_EQ(read_small_file(sim.robot.urdf_path, scratch, sizeof scratch, size), FileStatus::kOk);
    EXPECT_EQ(cell_hash(sim, scratch, size), hs);
}

TEST(CellConfigLoad, TablePublicKeyIsOptionalResolvedAndNotHashed) {
    const auto bytes = urdf_bytes();
    TempDir a;
    const Loaded base = load_doc(a, base_doc());
    ASSERT_EQ(base.status, ConfigStatus::kOk) << base.message;
    EXPECT_STREQ(base.cell.table_signing.public_key_path, "");  // none: tables need no signature
    const auto with_table = [](const std::string& key, const std::string& value) {
        Doc doc = base_doc();
        doc.sections.push_back({"[table]", {{key, value}}});
        return doc;
    };
    {  // relative to the cell's folder, like [camera] hand_eye; a signing key never changes the hash
        TempDir dir;
        const Loaded r = load_doc(dir, with_table("public_key", "\"keys/box.pub.pem\""));
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_EQ(std::string(r.cell.table_signing.public_key_path), dir.file("keys/box.pub.pem"));
        EXPECT_EQ(cell_hash(r.cell, bytes.data(), bytes.size()), cell_hash(base.cell, bytes.data(), bytes.size()));
    }
    {
        TempDir dir;
        const Loaded r = load_doc(dir, with_table("public_key", "\"/etc/parry/table.pub.pem\""));
        ASSERT_EQ(r.status, ConfigStatus::kOk) << r.message;
        EXPECT_STREQ(r.cell.table_signing.public_key_path, "/etc/parry/table.pub.pem");
    }
    struct Case {
        const char* key;
        const char* value;
        ConfigStatus status;
        const char* named;
    };
    const Case cases[] = {
        {"public_key", "\"\"", ConfigStatus::kOutOfRange, "table.public_key is empty"},
        {"public_key", "5", ConfigStatus::kWrongType, "table.public_key"},
        {"private_key", "\"k.pem\"", ConfigStatus::kUnknownKey, "unknown key table.private_key"},
    };
    for (const Case& c : cases) {
        TempDir dir;
        expect_rejected(load_doc(dir, with_table(c.key, c.value)), c.status, c.named, c.named);
    }
}

TEST(ReadSmallFile, ReadsTheWholeFileOrSaysWhyNot) {
    TempDir dir;
    write_file(dir.file("f.bin"), std::string("hello\0world", 11));
    unsigned char buffer[16] = {};
    std::size_t size = 0;
    ASSERT_EQ(read_small_file(dir.file("f.bin").c_str(), buffer, sizeof buffer, size), FileStatus::kOk);
    EXPECT_EQ(size, 11u);
    EXPECT_EQ(std::memcmp(buffer, "hello\0world", 11), 0);

    // Exactly the capacity is fine, one more byte is not.
    ASSERT_EQ(read_small_file(dir.file("f.bin").c_str(), buffer, 11, size), FileStatus::kOk);
    EXPECT_EQ(size, 11u);
    EXPECT_EQ(read_small_file(dir.file("f.bin").c_str(), buffer, 10, size), FileStatus::kTooLarge);

    write_file(dir.file("empty"), "");
    ASSERT_EQ(read_small_file(dir.file("empty").c_str(), buffer, sizeof buffer, size), FileStatus::kOk);
    EXPECT_EQ(size, 0u);

    EXPECT_EQ(read_small_file(dir.file("missing").c_str(), buffer, sizeof buffer, size), FileStatus::kOpenFailed);
    EXPECT_EQ(errno, ENOENT);
    EXPECT_EQ(read_small_file(dir.path().c_str(), buffer, sizeof buffer, size), FileStatus::kReadError);
    EXPECT_STREQ(file_status_name(FileStatus::kTooLarge), "too-large");
}

// toml++ 3.3 reaches __builtin_unreachable on non-ASCII characters it tests for whitespace
// (found by the cell_config and hand_eye fuzz targets); every reader of ours refuses them first,
// but for comments, where toml++ never tests them.
TEST(TomlText, NonAsciiOutsideCommentsIsFoundWhereItStands) {
    const auto at = [](std::string_view text) {
        const TextPosition p = toml_non_ascii_outside_comments(text);
        return std::to_string(p.line) + ":" + std::to_string(p.column);
    };
    EXPECT_EQ(at("a = 1\n"), "0:0");
    EXPECT_EQ(at("# S\xc3\xbc"
                 "d\nx = 1 # \xc3\xbc\n# \xe2\x80\x83\n"),
              "0:0");
    EXPECT_EQ(at("r\xef\xbb\x9f"
                 "xcX  =\n"),
              "1:2");  // the cell_config target's input
    EXPECT_EQ(at("t = [1.5, -0.2'\xef\xb3\xbf"
                 "5]\n"),
              "1:16");                                       // the hand_eye target's
    EXPECT_EQ(at("s = \"\"\"\\\n\xc2\xa7\"\"\"\n"), "2:1");  // upstream #190
    EXPECT_EQ(at("a = [1, 2] \xe2\x80\x83\n"), "1:12");      // an em space between tokens
    EXPECT_EQ(at("name = \"S\xc3\xbc"
                 "d\"\n"),
              "1:10");  // in a string too
    // A '#' inside a string starts no comment; escapes and closing quote runs are followed.
    EXPECT_EQ(at("a = \"# \xc3\xbc\"\n"), "1:8");
    EXPECT_EQ(at("a = \"\\\"# \xc3\xbc\"\n"), "1:10");
    EXPECT_EQ(at("a = \"\\\\\" # \xc3\xbc\n"), "0:0");
    EXPECT_EQ(at("s = '# \xc3\xbc'\n"), "1:8");
    EXPECT_EQ(at("s = \"\"\"\n# \xc3\xbc\n\"\"\"\n"), "2:3");
    EXPECT_EQ(at("s = \"\"\"x\\\"\"\"\"\" # \xc3\xbc\n"), "0:0");
    EXPECT_EQ(at("s = '''x'''' # \xc3\xbc\ny = 1\n\xc3\xbc"), "3:1");
}

TEST(TomlText, EveryTomlReaderRefusesIt) {
    const std::string text =
        "r\xef\xbb\x9f"
        "xcX  =\n";
    CellConfig cell;
    ErrorText error;
    EXPECT_EQ(parse_cell_config(text, "fuzz.toml", cell, error), ConfigStatus::kSyntaxError);
    EXPECT_STREQ(error.c_str(),
                 "fuzz.toml: line 1, column 2: a non-ASCII character outside a comment (parry's TOML "
                 "files are ASCII but for their comments)");
    HandEyeCalibration hand_eye;
    EXPECT_FALSE(parse_hand_eye(text, "hand-eye.toml", hand_eye, error));
    EXPECT_STREQ(error.c_str(),
                 "hand-eye.toml: line 1, column 2: a non-ASCII character outside a comment (parry's "
                 "TOML files are ASCII but for their comments)");
    const std::string fine =
        "name = \"Sued\"  # S\xc3\xbc"
        "d\n";
    EXPECT_NE(parse_cell_config(fine, "fine.toml", cell, error), ConfigStatus::kSyntaxError) << error.c_str();
}
}  // namespace
}  // namespace parry
