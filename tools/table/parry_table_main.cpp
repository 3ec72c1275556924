// parry-table: build, merge, inspect and query the tunnel -> trajectory table.
//
//   parry-table build CELL.toml -o OUT [--shard K/N] [--jobs J] [--insat on|off]
//   parry-table merge -o OUT PART...
//   parry-table inspect FILE [--png OUT.png|OUT.svg] [--cell CELL.toml]
//   parry-table query FILE --p0 X,Y,Z --v0 VX,VY,VZ [--frame base|world] [--cell CELL.toml]
//   parry-table sample FILE [--throws N] [--seed S] [--distance MIN,MAX]
//   parry-table keygen --out DIR
//   parry-table sign FILE --key PRIVATE.pem
#include <unistd.h>

#include <algorithm>
#include <chrono>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cell/cell_setup.hpp"
#include "parry/command_line.hpp"
#include "parry/table_query.hpp"
#include "table/table_builder.hpp"
#include "table/table_coverage.hpp"
#include "table/sample_throws.hpp"
#include "table/table_file.hpp"
#include "table/table_signing.hpp"

namespace {

using parry::table::Unreachable;

int usage(const char* problem) {
    if (problem != nullptr) std::fprintf(stderr, "parry-table: %s\n", problem);
    std::fprintf(stderr,
                 "usage:\n"
                 "  parry-table build CELL.toml -o OUT [--shard K/N] [--jobs J] [--insat on|off]\n"
                 "  parry-table merge -o OUT PART...\n"
                 "  parry-table inspect FILE [--png OUT.png|OUT.svg] [--cell CELL.toml]\n"
                 "  parry-table query FILE --p0 X,Y,Z --v0 VX,VY,VZ [--frame base|world] [--cell CELL.toml]\n"
                 "  parry-table sample FILE [--throws N] [--seed S] [--distance MIN,MAX]\n"
                 "  parry-table keygen --out DIR      (Ed25519 pair: DIR/table-signing.key.pem, .pub.pem)\n"
                 "  parry-table sign FILE --key PRIVATE.pem   (writes FILE.sig)\n");
    return 2;
}

struct Args {
    std::vector<std::string> positional;
    std::vector<std::pair<std::string, std::string>> options;
    [[nodiscard]] std::optional<std::string> get(const std::string& name) const {
        for (const auto& [key, value] : options)
            if (key == name) return value;
        return std::nullopt;
    }
};

// Every option takes a value; anything else is positional.
bool parse_args(int argc, char** argv, int first, const std::vector<std::string>& known, Args& args,
                std::string& error) {
    for (int i = first; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg.size() > 1 && arg[0] == '-') {
            bool is_known = false;
            for (const auto& k : known) is_known = is_known || k == arg;
            if (!is_known) {
                error = "unknown option " + arg;
                return false;
            }
            if (i + 1 >= argc) {
                error = arg + " needs a value";
                return false;
            }
            args.options.emplace_back(arg, argv[++i]);
        } else {
            args.positional.push_back(arg);
        }
    }
    return true;
}

bool parse_vector(const std::string& text, const char* name, Eigen::Vector3d& out, std::string& error) {
    std::stringstream stream(text);
    std::string item;
    int n = 0;
    while (std::getline(stream, item, ',')) {
        char* end = nullptr;
        const double value = std::strtod(item.c_str(), &end);
        if (n >= 3 || end == item.c_str() || *end != '\0' || !std::isfinite(value)) {
            error = std::string(name) + " = '" + text + "' is not three finite numbers X,Y,Z";
            return false;
        }
        out[n++] = value;
    }
    if (n != 3) {
        error = std::string(name) + " = '" + text + "' is not three finite numbers X,Y,Z";
        return false;
    }
    return true;
}

void print_progress(const parry::BuildProgress& p, bool terminal) {
    const double rate = p.elapsed > 0.0 ? static_cast<double>(p.done) / p.elapsed : 0.0;
    const double eta = rate > 0.0 ? static_cast<double>(p.total - p.done) / rate : 0.0;
    if (!terminal) return;
    constexpr int kBar = 30;
    const int filled =
        p.total > 0 ? static_cast<int>(kBar * static_cast<double>(p.done) / static_cast<double>(p.total)) : kBar;
    std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu tunnels  %.0f/s  ETA %.0fs ", filled, "##############################",
                 kBar - filled, "", p.done, p.total, rate, eta);
    if (p.done == p.total) std::fprintf(stderr, "\n");
}

int command_build(const Args& args) {
    if (args.positional.size() != 1) return usage("build needs exactly one CELL.toml");
    const auto out_path = args.get("-o");
    if (!out_path) return usage("build needs -o OUT");
    parry::BuildOptions options;
    if (const auto shard = args.get("--shard")) {
        unsigned k = 0, n = 0;
        char tail = 0;
        if (std::sscanf(shard->c_str(), "%u/%u%c", &k, &n, &tail) != 2 || n == 0 || k >= n) {
            std::fprintf(stderr, "parry-table: --shard '%s' must be K/N with 0 <= K < N\n", shard->c_str());
            return 2;
        }
        options.shard_index = k;
        options.shard_count = n;
    }
    if (const auto jobs = args.get("--jobs")) options.jobs = std::atoi(jobs->c_str());
    if (const auto insat = args.get("--insat")) {
        if (*insat != "on" && *insat != "off") {
            std::fprintf(stderr, "parry-table: --insat '%s' must be on or off\n", insat->c_str());
            return 2;
        }
        options.insat = *insat == "on";
    }
    const bool terminal = isatty(STDERR_FILENO) != 0;
    options.progress = [terminal](const parry::BuildProgress& p) { print_progress(p, terminal); };

    parry::CellSetup cell;
    std::string error;
    if (!parry::load_cell_setup(args.positional[0], cell, error)) {
        std::fprintf(stderr, "parry-table: %s\n", error.c_str());
        return 1;
    }
    parry::TableContent content;
    parry::BuildSummary summary;
    if (!parry::build_table(cell, options, content, summary, error) || !parry::write_table(content, *out_path, error)) {
        std::fprintf(stderr, "parry-table: %s\n", error.c_str());
        return 1;
    }
    const std::size_t open = summary.tunnels - summary.by_reason[static_cast<int>(Unreachable::kPinched)];
    std::printf("built %s from %s (shard %u/%u)\n", out_path->c_str(), args.positional[0].c_str(), options.shard_index,
                options.shard_count);
    std::printf("  tunnels        %zu (%zu pinched, %zu open)\n", summary.tunnels,
                summary.by_reason[static_cast<int>(Unreachable::kPinched)], open);
    std::printf("  feasible       %zu  (%.1f%% of open tunnels reachable; %zu already blocked at home)\n",
                summary.feasible,
                open > 0 ? 100.0 * static_cast<double>(summary.feasible) / static_cast<double>(open) : 0.0,
                summary.covered_at_home);
    for (int r = 2; r <= 5; ++r) {
        std::printf("  unreachable    %-14s %zu\n", parry::table::unreachable_name(static_cast<Unreachable>(r)),
                    summary.by_reason[r]);
    }
    std::printf("  duration       least %.3f s, mean %.3f s, max %.3f s\n", summary.min_duration, summary.mean_duration,
                summary.max_duration);
    std::printf("  wall time      %.1f s (%.0f tunnels/s, %zu candidates collision-checked)\n", summary.wall_time,
                summary.wall_time > 0 ? static_cast<double>(summary.tunnels) / summary.wall_time : 0.0,
                summary.collision_checked);
    if (summary.insat_tunnels > 0) {
        const double n = static_cast<double>(summary.insat_tunnels);
        std::printf(
            "  INSAT          ran on %zu all-colliding tunnels: %zu recovered, %zu too slow; "
            "%.1f expansions and %.3f s per tunnel (max %.3f s)\n",
            summary.insat_tunnels, summary.insat_recovered, summary.insat_too_slow,
            static_cast<double>(summary.insat_expansions) / n, summary.insat_time_total / n, summary.insat_time_max);
    }
    return 0;
}

int command_merge(const Args& args) {
    const auto out_path = args.get("-o");
    if (!out_path || args.positional.empty()) return usage("merge needs -o OUT and at least one PART");
    std::vector<parry::TableContent> parts(args.positional.size());
    std::string error;
    for (std::size_t i = 0; i < parts.size(); ++i) {
        if (!parry::read_table(args.positional[i], parts[i], error)) {
            std::fprintf(stderr, "parry-table: %s\n", error.c_str());
            return 1;
        }
    }
    parry::TableContent merged;
    if (!parry::merge_shards(parts, merged, error) || !parry::write_table(merged, *out_path, error)) {
        std::fprintf(stderr, "parry-table: %s\n", error.c_str());
        return 1;
    }
    std::printf("merged %zu parts into %s (%zu tunnels)\n", parts.size(), out_path->c_str(), merged.tunnel_count());
    return 0;
}

int command_keygen(const Args& args) {
    const auto dir = args.get("--out");
    if (!dir || !args.positional.empty()) return usage("keygen needs --out DIR and nothing else");
    std::string private_path;
    std::string public_path;
    std::string error;
    if (!parry::generate_signing_keys(*dir, private_path, public_path, error)) {
        std::fprintf(stderr, "parry-table: keygen: %s\n", error.c_str());
        return 1;
    }
    std::printf(
        "private key %s (mode 0600: keep it on the build host)\npublic key %s (for the box: [table] "
        "public_key)\n",
        private_path.c_str(), public_path.c_str());
    return 0;
}

int command_sign(const Args& args) {
    const auto key = args.get("--key");
    if (!key || args.positional.size() != 1) return usage("sign needs one FILE and --key PRIVATE.pem");
    std::string signature_path;
    std::string error;
    if (!parry::sign_table_file(args.positional[0], *key, signature_path, error)) {
        std::fprintf(stderr, "parry-table: sign: %s\n", error.c_str());
        return 1;
    }
    std::printf("signed %s: %s\n", args.positional[0].c_str(), signature_path.c_str());
    return 0;
}

std::optional<std::uint64_t> cell_hash_of(const Args& args, std::string& error, bool& failed) {
    failed = false;
    const auto cell_path = args.get("--cell");
    if (!cell_path) return std::nullopt;
    parry::CellSetup cell;
    if (!parry::load_cell_setup(*cell_path, cell, error)) {
        failed = true;
        return std::nullopt;
    }
    return cell.cell_hash;
}

int command_inspect(const Args& args) {
    if (args.positional.size() != 1) return usage("inspect needs exactly one FILE");
    const std::string& path = args.positional[0];
    std::string error;
    bool failed = false;
    const auto hash = cell_hash_of(args, error, failed);
    if (failed) {
        std::fprintf(stderr, "parry-table: %s\n", error.c_str());
        return 1;
    }
    parry::TableContent content;
    if (!parry::read_table(path, content, error, hash)) {
        std::printf("%s: INVALID: %s\n", path.c_str(), error.c_str());
        return 1;
    }
    const parry::TableCoverage coverage = parry::table_coverage(content);
    std::printf("%s: valid%s\n", path.c_str(), hash ? " (cell hash matches --cell)" : "");
    std::printf("  format          version %u, built by %s, shard %u/%u\n", parry::table::kFormatVersion,
                content.tool_version.c_str(), content.shard_index, content.shard_count);
    std::printf("  cell hash       %016llx\n", static_cast<unsigned long long>(content.cell_hash));
    std::printf("  domes           outer %d cells, inner %d cells, cell size <= %.3f m, shield %.3f m\n",
                coverage.outer.cell_count, coverage.inner.cell_count, content.dome.cell_size, content.dome.shield_side);
    std::printf("  tunnels         %zu, %zu open, %zu reachable (%.1f%% of open)\n", coverage.total.tunnels,
                coverage.total.open(), coverage.total.reachable, 100.0 * coverage.total.reachable_fraction());
    std::printf("  trajectories    %zu distinct; duration least %.3f s, mean %.3f s, max %.3f s\n",
                coverage.unique_trajectories, coverage.min_duration, coverage.mean_duration, coverage.max_duration);
    for (int r = 1; r <= 5; ++r) {
        if (coverage.by_reason[static_cast<std::size_t>(r)] == 0) continue;
        std::printf("  unreachable     %-14s %zu\n", parry::table::unreachable_name(static_cast<Unreachable>(r)),
                    coverage.by_reason[static_cast<std::size_t>(r)]);
    }
    std::printf("  coverage per outer face (share of open tunnels reachable):\n");
    for (int f = 0; f < parry::kFaceCount; ++f) {
        if (!coverage.outer.face_is_cut(f)) continue;
        const parry::CellCoverage& face = coverage.per_face[static_cast<std::size_t>(f)];
        std::printf("    %s  %3dx%-3d cells  %6zu open  %6zu reachable  %5.1f%%\n", parry::face_name(f),
                    coverage.outer.nu[f], coverage.outer.nv[f], face.open(), face.reachable,
                    100.0 * face.reachable_fraction());
    }
    // A heat-map gnuplot cannot draw is skipped: the figures above are the report.
    if (const auto png = args.get("--png")) {
        parry::HeatMap map = parry::coverage_heat_map(coverage);
        map.run = path + ", built by " + content.tool_version + ", commit " + parry::source_commit();
        const parry::ChartFile file{*png, std::max(700, 380 * static_cast<int>(map.panels.size()) + 120), 520};
        if (parry::draw_chart(parry::gnuplot_script(map, file), error)) {
            std::printf("  heat-map        %s\n", png->c_str());
        } else {
            std::fprintf(stderr, "parry-table: chart %s skipped: %s\n", png->c_str(), error.c_str());
        }
    }
    return 0;
}

int command_query(const Args& args) {
    if (args.positional.size() != 1) return usage("query needs exactly one FILE");
    const auto p0 = args.get("--p0");
    const auto v0 = args.get("--v0");
    if (!p0 || !v0) return usage("query needs --p0 X,Y,Z and --v0 VX,VY,VZ");
    const std::string frame = args.get("--frame").value_or("base");
    if (frame != "base" && frame != "world") return usage("--frame must be base or world");
    parry::BallisticPath path;
    std::string error;
    bool failed = false;
    if (!parse_vector(*p0, "--p0", path.p0, error) || !parse_vector(*v0, "--v0", path.v0, error)) {
        std::fprintf(stderr, "parry-table: %s\n", error.c_str());
        return 2;
    }
    const auto hash = cell_hash_of(args, error, failed);
    if (failed) {
        std::fprintf(stderr, "parry-table: %s\n", error.c_str());
        return 1;
    }
    parry::TableView view;
    parry::ErrorText load_error;
    const auto status = view.open(args.positional[0].c_str(), hash.value_or(0), load_error,
                                  hash ? parry::HashCheck::kVerify : parry::HashCheck::kSkip);
    if (status != parry::LoadStatus::kOk) {
        std::fprintf(stderr, "parry-table: %s\n", load_error.c_str());
        return 1;
    }
    const parry::TableQuery query(view);
    const parry::TableAnswer answer = frame == "base" ? query.query_base(path) : query.query_world(path);
    const parry::TunnelLocation& where = answer.location;
    if (answer.status == parry::AnswerStatus::kNoTunnel) {
        std::printf("no tunnel: %s\n", parry::locate_status_name(where.status));
        return 0;
    }
    std::printf("tunnel: outer cell %d (face %s) at t=%.3f s, inner cell %d (face %s) at t=%.3f s\n", where.outer_cell,
                parry::face_name(where.outer.face), where.outer.time, where.inner_cell,
                parry::face_name(where.inner.face), where.inner.time);
    std::printf("  entry world (%.3f, %.3f, %.3f) -> (%.3f, %.3f, %.3f)\n", where.outer.point.x(),
                where.outer.point.y(), where.outer.point.z(), where.inner.point.x(), where.inner.point.y(),
                where.inner.point.z());
    if (answer.status == parry::AnswerStatus::kUnreachable) {
        std::printf("answer: unreachable (%s)\n", parry::table::unreachable_name(answer.reason));
        return 0;
    }
    const parry::table::TrajectoryRecord& t = *answer.trajectory;
    std::printf("answer: trajectory %u: degree %u, %u control points, duration %.3f s, blocks at t=%.3f s\n",
                answer.trajectory_id, t.degree, t.control_point_count, t.duration, t.block_time);
    std::printf("  shield at world (%.3f, %.3f, %.3f), normal (%.3f, %.3f, %.3f), %.3f m along the centerline\n",
                t.shield_position[0], t.shield_position[1], t.shield_position[2], t.shield_normal[0],
                t.shield_normal[1], t.shield_normal[2], t.centerline_distance);
    std::printf("  goal q (rad): %.4f %.4f %.4f %.4f %.4f %.4f\n", t.goal[0], t.goal[1], t.goal[2], t.goal[3],
                t.goal[4], t.goal[5]);
    const double slack = answer.ball_at_shield_time - t.block_time;
    std::printf(
        "  time budget: ball crosses the shield plane at t=%.3f s; shield in place %.3f s after start: "
        "%.3f s to spare if started at t=0\n",
        answer.ball_at_shield_time, t.block_time, slack);
    return 0;
}

// Seeded throws at the inner dome, each answered by the table: what `make demo` shows until the
// simulated cell exists.
int command_sample(const Args& args) {
    if (args.positional.size() != 1) return usage("sample needs exactly one FILE");
    const int throws = std::atoi(args.get("--throws").value_or("12").c_str());
    const auto seed = static_cast<std::uint64_t>(std::strtoull(args.get("--seed").value_or("1").c_str(), nullptr, 10));
    parry::ThrowDistribution distribution;
    if (const auto band = args.get("--distance")) {
        if (std::sscanf(band->c_str(), "%lf,%lf", &distribution.min_distance, &distribution.max_distance) != 2 ||
            !(distribution.min_distance > 0.0 && distribution.min_distance <= distribution.max_distance)) {
            return usage("--distance must be MIN,MAX in metres with 0 < MIN <= MAX");
        }
    }
    if (throws <= 0) return usage("--throws must be a positive number");
    parry::TableView view;
    parry::ErrorText load_error;
    if (view.open(args.positional[0].c_str(), 0, load_error, parry::HashCheck::kSkip) != parry::LoadStatus::kOk) {
        std::fprintf(stderr, "parry-table: %s\n", load_error.c_str());
        return 1;
    }
    const parry::TableQuery query(view);
    const auto samples = parry::sample_throws(query.inner(), distribution, throws, seed);
    // The paper's measured perception (82.9 ms) and overhead (50 ms) on its hardware.
    constexpr double kPaperPerceptionAndOverhead = 0.0829 + 0.050;
    int found = 0, answered = 0, in_time = 0, by_alternative = 0;
    std::vector<double> query_ns;
    std::printf("%-4s %-7s %-30s %-24s %s\n", "#", "dist", "tunnel (outer -> inner)", "answer", "time budget");
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const auto& path = samples[i].path;
        const auto t0 = std::chrono::steady_clock::now();
        constexpr int kRepeats = 1000;
        parry::TableAnswer answer;
        for (int r = 0; r < kRepeats; ++r) answer = query.query_world(path);
        query_ns.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() /
                           kRepeats);
        char tunnel[64] = "-";
        char verdict[64] = "";
        char budget[96] = "";
        if (answer.status != parry::AnswerStatus::kNoTunnel) {
            ++found;
            std::snprintf(tunnel, sizeof tunnel, "%s#%d -> %s#%d", parry::face_name(answer.location.outer.face),
                          answer.location.outer_cell, parry::face_name(answer.location.inner.face),
                          answer.location.inner_cell);
        }
        bool late = answer.status == parry::AnswerStatus::kUnreachable;
        if (answer.status == parry::AnswerStatus::kTrajectory) {
            ++answered;
            const double spare =
                answer.ball_at_shield_time - kPaperPerceptionAndOverhead - answer.trajectory->block_time;
            in_time += spare >= 0.0;
            late = spare < 0.0;
            std::snprintf(verdict, sizeof verdict, "trajectory %u (%.3f s)", answer.trajectory_id,
                          answer.trajectory->duration);
            std::snprintf(budget, sizeof budget, "ball at shield %.3f s, %s by %.3f s", answer.ball_at_shield_time,
                          spare >= 0.0 ? "in time" : "late", std::abs(spare));
        } else if (answer.status == parry::AnswerStatus::kUnreachable) {
            std::snprintf(verdict, sizeof verdict, "unreachable: %s", parry::table::unreachable_name(answer.reason));
        } else {
            std::snprintf(verdict, sizeof verdict, "%s", parry::locate_status_name(answer.location.status));
        }
        char alternative[64] = "";
        if (late) {
            const parry::Alternative alt = query.fastest_alternative(answer, path, kPaperPerceptionAndOverhead);
            if (alt.found) {
                ++by_alternative;
                std::snprintf(alternative, sizeof alternative, "; alternative %u in time by %.3f s", alt.trajectory_id,
                              alt.ball_at_shield_time - kPaperPerceptionAndOverhead - alt.block_time);
            }
        }
        std::printf("%-4zu %5.2f m %-30s %-24s %s%s\n", i + 1, samples[i].distance, tunnel, verdict, budget,
                    alternative);
    }
    std::sort(query_ns.begin(), query_ns.end());
    const auto n = static_cast<double>(samples.size());
    std::printf(
        "\n%d throws (seed %llu, %.1f-%.1f m): %d through a tunnel, %d answered with a trajectory (%.0f%%), "
        "%d in time (%.0f%%)\n",
        throws, static_cast<unsigned long long>(seed), distribution.min_distance, distribution.max_distance, found,
        answered, 100.0 * answered / n, in_time, 100.0 * in_time / n);
    std::printf(
        "with the fastest feasible alternative (a neighbouring tunnel's trajectory that also stops the ball): "
        "%d more in time, %d (%.0f%%) in all\n",
        by_alternative, in_time + by_alternative, 100.0 * (in_time + by_alternative) / n);
    std::printf(
        "in time = shield in place before the ball reaches it, after the paper's perception + overhead "
        "(%.1f ms) and starting the trajectory at once\n",
        1000.0 * kPaperPerceptionAndOverhead);
    std::printf("query time: min %.0f ns, median %.0f ns, max %.0f ns\n", query_ns.front(),
                query_ns[query_ns.size() / 2], query_ns.back());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parry-table")) return 2;
    if (argc < 2) return usage(nullptr);
    const std::string command = argv[1];
    Args args;
    std::string error;
    std::vector<std::string> known;
    if (command == "build")
        known = {"-o", "--shard", "--jobs", "--insat"};
    else if (command == "merge")
        known = {"-o"};
    else if (command == "inspect")
        known = {"--png", "--cell"};
    else if (command == "query")
        known = {"--p0", "--v0", "--frame", "--cell"};
    else if (command == "sample")
        known = {"--throws", "--seed", "--distance"};
    else if (command == "keygen")
        known = {"--out"};
    else if (command == "sign")
        known = {"--key"};
    else if (command == "--help" || command == "-h") {
        usage(nullptr);
        return 0;
    } else
        return usage(("unknown command '" + command + "'").c_str());
    if (!parse_args(argc, argv, 2, known, args, error)) return usage(error.c_str());
    if (command == "build") return command_build(args);
    if (command == "merge") return command_merge(args);
    if (command == "inspect") return command_inspect(args);
    if (command == "sample") return command_sample(args);
    if (command == "keygen") return command_keygen(args);
    if (command == "sign") return command_sign(args);
    return command_query(args);
}
