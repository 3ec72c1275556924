// parryd: the controller firmware.
//
//   parryd --cell CELL.toml (--table FILE | --slots DIR) --check
//       start-up only: config, cell hash, table validation (A/B fallback), then exit
//   parryd --cell CELL.toml (--table FILE | --slots DIR) [--observations FIFO_OR_FILE]
//          [--record DIR] [--record-frames DIR [--record-seconds S]] [--socket PATH] [--dev]
//          [--alloc-probe] [--sim-clock /NAME] [--intercept-mode commit-once|continuous]
//       the daemon: init (config, cell hash, table, EGM link, CAN bus, preallocated modules,
//       mlockall, SCHED_FIFO + CPU affinity from [realtime]), then the threads —
//         control    (RT, paced by EGM)   ControlModule::Run()
//         CAN        (RT, 100 Hz)         CanModule::Run()          [when the bus is up]
//         perception (RT, paced by input) ObservationInput::Run() with --observations, else
//                                         PerceptionModule::Run() on the [camera] frames
//         logger     (non-RT)             LoggerModule::Run(): log lines, flight records, parryctl,
//                                         table re-verification, systemd notifications
//         recorder   (non-RT)             FrameRecorder::Run() with --record-frames: each track's
//                                         camera frames to DIR/track-NNNN.rec, a recording
//                                         [camera] source = "replay" plays; the ring holds the
//                                         last S s of frames (--record-seconds, default 2)
//       until SIGINT/SIGTERM. In production mode ([realtime] mode, the default) missing real-time
//       privileges refuse the start; in development mode (mode = "development" or --dev) they
//       are warnings. A [can] bus marked required refuses the start when it cannot be opened; an
//       optional one is a warning and parryd runs without it. --alloc-probe (tests) makes the
//       logger thread allocate once after init, to show the allocation guard trips.
//       --sim-clock /NAME (development mode with --observations only; production refuses it):
//       parryd's clock is a lock-step simulator's clock page (parry/sim_clock.hpp, parry-sim run
//       --lockstep --clock-shm /NAME), waited for up to 10 s at init, so that a lock-step run is
//       deterministic end to end.
//       --intercept-mode overrides [perception] mode (to measure both modes on the same cell).
// Exit status: 0 clean, 1 init failed, 2 usage, 3 an allocation happened on a loop thread.
#include <pthread.h>
#include <signal.h>
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <type_traits>

#include "daemon/alloc_guard.inc"
#include "daemon/can_module.hpp"
#include "daemon/control_module.hpp"
#include "daemon/frame_recorder.hpp"
#include "daemon/logger_module.hpp"
#include "daemon/observation_input.hpp"
#include "daemon/perception_module.hpp"
#include "daemon/realtime.hpp"
#include "daemon/status_sources.hpp"
#include "daemon/systemd_notify.hpp"
#include "execute/collision_certifier.hpp"
#include "parry/cell_config_toml.hpp"
#include "parry/cell_hash.hpp"
#include "parry/collision_model.hpp"
#include "parry/command_line.hpp"
#include "parry/hand_eye_file.hpp"
#include "parry/irb1600_collision.hpp"
#include "parry/ctl_protocol.hpp"
#include "parry/monotonic_clock.hpp"
#include "parry/sim_clock.hpp"
#include "parry/table_loader.hpp"
#include "parry/table_query.hpp"
#include "parry/table_signature.hpp"

namespace {

using parry::daemon::LoggerModule;
using parry::daemon::LogLevel;

// Static, so start-up needs no allocation beyond toml++'s while parsing.
parry::CellConfig g_cell;
unsigned char g_urdf_scratch[parry::kMaxUrdfBytes];
parry::TableView g_table;
parry::EgmLink g_link;
parry::daemon::Handoffs g_handoffs;
parry::daemon::StatusSources g_status_sources;
parry::daemon::CommitRing g_commits;
parry::daemon::AimRing g_aims;
parry::CollisionModel g_collision;
parry::daemon::ThrowResultRing g_throw_results;
parry::daemon::SystemdNotifier g_systemd;

int usage(const char* problem) {
    std::fprintf(stderr,
                 "parryd: %s\nusage: parryd --cell CELL.toml (--table FILE | --slots DIR) --check\n"
                 "       parryd --cell CELL.toml (--table FILE | --slots DIR) [--observations FIFO_OR_FILE]\n"
                 "              [--record DIR] [--record-frames DIR [--record-seconds S]] [--socket PATH]\n"
                 "              [--dev] [--sim-clock /NAME] [--intercept-mode commit-once|continuous]\n",
                 problem);
    return 2;
}

// --alloc-probe (tests only): the logger thread allocates once after its init, so a test can
// show the guard catches it (exit status 3).
bool g_alloc_probe = false;
void* volatile g_probe_block = nullptr;

template <typename Module>
void* loop_body(void* argument) {
    auto* module = static_cast<Module*>(argument);
    parry::daemon::alloc_guard_enter_loop();
    if constexpr (std::is_same_v<Module, parry::daemon::LoggerModule>) {
        if (g_alloc_probe) g_probe_block = std::malloc(64);
    }
    while (!g_handoffs.stop.load(std::memory_order_relaxed)) module->Run();
    return nullptr;
}

struct Arguments {
    const char* cell_path = nullptr;
    const char* table_path = nullptr;
    const char* slots_dir = nullptr;
    const char* observations = nullptr;
    const char* record_dir = nullptr;
    const char* record_frames_dir = nullptr;
    double record_seconds = 2.0;
    const char* socket_path = parry::ctl::kDefaultCtlSocket;
    const char* sim_clock = nullptr;
    const char* intercept_mode = nullptr;
    bool check = false;
    bool dev = false;
};

// The command line (usage above); 0, or the exit status.
int parse_arguments(int argc, char** argv, Arguments& a) {
    parry::LongOptions long_options(argc, argv);
    if (!long_options.apply(argc, argv, "parryd")) return 2;
    for (int i = 1; i < argc; ++i) {
        const bool has_value = i + 1 < argc;
        if (std::strcmp(argv[i], "--cell") == 0 && has_value) {
            a.cell_path = argv[++i];
        } else if (std::strcmp(argv[i], "--table") == 0 && has_value) {
            a.table_path = argv[++i];
        } else if (std::strcmp(argv[i], "--slots") == 0 && has_value) {
            a.slots_dir = argv[++i];
        } else if (std::strcmp(argv[i], "--observations") == 0 && has_value) {
            a.observations = argv[++i];
        } else if (std::strcmp(argv[i], "--sim-clock") == 0 && has_value) {
            a.sim_clock = argv[++i];
        } else if (std::strcmp(argv[i], "--record") == 0 && has_value) {
            a.record_dir = argv[++i];
        } else if (std::strcmp(argv[i], "--record-frames") == 0 && has_value) {
            a.record_frames_dir = argv[++i];
        } else if (std::strcmp(argv[i], "--record-seconds") == 0 && has_value) {
            char* end = nullptr;
            a.record_seconds = std::strtod(argv[++i], &end);
            if (end == argv[i] || *end != '\0') return usage("--record-seconds takes a number of seconds");
        } else if (std::strcmp(argv[i], "--socket") == 0 && has_value) {
            a.socket_path = argv[++i];
        } else if (std::strcmp(argv[i], "--intercept-mode") == 0 && has_value) {
            a.intercept_mode = argv[++i];
        } else if (std::strcmp(argv[i], "--check") == 0) {
            a.check = true;
        } else if (std::strcmp(argv[i], "--dev") == 0) {
            a.dev = true;
        } else if (std::strcmp(argv[i], "--alloc-probe") == 0) {
            g_alloc_probe = true;
        } else {
            return usage("unknown or incomplete argument");
        }
    }
    if (a.cell_path == nullptr) return usage("--cell is required");
    if ((a.table_path == nullptr) == (a.slots_dir == nullptr)) return usage("give exactly one of --table and --slots");
    if (a.record_frames_dir != nullptr && a.observations != nullptr) {
        return usage("--record-frames records camera frames: it cannot go with --observations");
    }

    return 0;
}

// Configure: the cell, its collision model, the camera's mount, the cell hash and the table,
// checked and printed; `--check` ends here. 0, or the exit status.
int configure(Arguments& a, std::uint64_t& hash) {
    parry::ErrorText error;
    if (parry::load_cell_config(a.cell_path, g_cell, error) != parry::ConfigStatus::kOk) {
        std::fprintf(stderr, "parryd: config: %s\n", error.c_str());
        return 1;
    }
    if (a.intercept_mode != nullptr) {
        if (std::strcmp(a.intercept_mode, "continuous") == 0) {
            g_cell.perception.mode = parry::InterceptMode::kContinuous;
        } else if (std::strcmp(a.intercept_mode, "commit-once") == 0) {
            g_cell.perception.mode = parry::InterceptMode::kCommitOnce;
        } else {
            return usage("--intercept-mode takes commit-once or continuous");
        }
    }
    // The cell's collision model, which certifies every motion continuous mode generates.
    {
        parry::LinkPrimitive primitives[parry::kIrb1600PrimitiveCount];
        const int count = parry::irb1600_6_12_primitives(primitives);
        const parry::CollisionModelInput input = parry::collision_input_from_cell(
            g_cell, parry::irb1600_6_12_geometry(),
            std::span<const parry::LinkPrimitive>(primitives, static_cast<std::size_t>(count)));
        if (g_collision.build(input, error) != parry::CollisionModelStatus::kOk) {
            std::fprintf(stderr, "parryd: %s: collision model: %s\n", a.cell_path, error.c_str());
            return 1;
        }
    }
    parry::HandEyeCalibration hand_eye;
    if (!parry::load_camera_hand_eye(g_cell.camera, hand_eye, error)) {
        std::fprintf(stderr, "parryd: config: %s\n", error.c_str());
        return 1;
    }
    {
        const Eigen::Vector3d t = g_cell.camera.T_base_camera().translation();
        if (g_cell.camera.hand_eye_loaded) {
            std::printf(
                "parryd: camera: T_base_camera from %s (%d samples, position rms %.3g m): translation "
                "%.6f %.6f %.6f m\n",
                g_cell.camera.hand_eye_path, hand_eye.samples, hand_eye.position_rms, t.x(), t.y(), t.z());
        } else {
            std::printf(
                "parryd: camera: T_base_camera from [camera.T_base_camera] (or its default): "
                "translation %.6f %.6f %.6f m\n",
                t.x(), t.y(), t.z());
        }
    }
    const parry::FileStatus urdf = parry::cell_hash_from_urdf_file(g_cell, g_urdf_scratch, sizeof g_urdf_scratch, hash);
    if (urdf != parry::FileStatus::kOk) {
        std::fprintf(stderr, "parryd: %s: cannot read the URDF: %s\n", g_cell.robot.urdf_path,
                     parry::file_status_name(urdf));
        return 1;
    }
    // [table] public_key: only a table signed with its private key is used (table_signature.hpp).
    // Checked here once, at load: OpenSSL allocates, and the logger's periodic re-verification
    // (CRCs) already catches bytes changing under the mapping; whoever could rewrite the slot in
    // place with valid CRCs could as well replace the key file itself.
    parry::TablePublicKey public_key;
    const bool signed_only = g_cell.table_signing.public_key_path[0] != '\0';
    if (signed_only && !public_key.load(g_cell.table_signing.public_key_path, error)) {
        std::fprintf(stderr, "parryd: config: table.public_key: %s\n", error.c_str());
        return 1;
    }
    const parry::TableAuthenticator* authenticator = signed_only ? &public_key : nullptr;
    char slot = '-';
    const parry::LoadStatus status = a.table_path != nullptr
                                         ? g_table.open(a.table_path, hash, error, parry::HashCheck::kVerify,
                                                        parry::ShardPolicy::kRequireComplete, authenticator)
                                         : parry::open_active_slot(a.slots_dir, hash, g_table, error, &slot,
                                                                   parry::HashCheck::kVerify, authenticator);
    if (status != parry::LoadStatus::kOk) {
        std::fprintf(stderr, "parryd: table refused (%s): %s\n", parry::load_status_name(status), error.c_str());
        return 1;
    }
    // A fallback to the other slot succeeds but leaves a note that must reach the log.
    if (!error.empty()) std::fprintf(stderr, "parryd: warning: %s\n", error.c_str());
    char source[16] = "";
    if (a.slots_dir != nullptr) std::snprintf(source, sizeof source, " (slot %c)", slot);
    std::printf("parryd: cell '%s' (hash %016llx): table ok%s: %u tunnels, %u trajectories, built by %s\n", g_cell.name,
                static_cast<unsigned long long>(hash), source, g_table.tunnel_count(), g_table.trajectory_count(),
                g_table.header().tool_version);
    if (signed_only) std::printf("parryd: table signature ok (Ed25519, key %s)\n", public_key.path());
    if (g_cell.realtime.mode == parry::RunMode::kDevelopment) a.dev = true;
    return 0;
}

// The running daemon: its modules (static, built before any thread starts) and threads.
struct Daemon {
    parry::daemon::LoggerModule* logger = nullptr;
    parry::daemon::ControlModule* control = nullptr;
    parry::daemon::CanModule* can = nullptr;
    parry::daemon::ObservationInput* observation_input = nullptr;
    parry::daemon::PerceptionModule* camera_perception = nullptr;
    parry::daemon::FrameRecorder* recorder = nullptr;
    bool camera = false;     // perception runs on the [camera] frames
    bool recording = false;  // --record-frames is on
    sigset_t signals{};      // SIGINT/SIGTERM, taken by sigwait() in main's thread only
    struct Started {
        pthread_t thread{};
        bool running = false;
    } threads[5];
};

// What `parryctl status` and `stats` collect: the counters and timings of the modules that run
// (the recorder's are added when it is set up), in the order `parryctl stats` lists them.
void register_status_sources(const parry::daemon::ControlModule& control, const parry::daemon::CanModule& can,
                             const parry::daemon::ObservationInput& observation_input,
                             const parry::daemon::AimSender& observation_aims,
                             const parry::daemon::PerceptionModule& camera_perception, bool observations) {
    parry::daemon::StatusSources& s = g_status_sources;
    s.control = &control.counters();
    s.egm = &control.egm_counters();
    s.can = &can.counters();
    const parry::daemon::AimSender& aims = observations ? observation_aims : camera_perception.aim_sender();
    s.aims = &aims.counters();
    if (!observations) s.perception = &camera_perception.counters();
    const parry::daemon::TimingStat* timings[] = {
        &control.egm_latency(),
        &control.egm_interval(),
        &control.cycle_work(),
        &control.handover(),
        observations ? &observation_input.query_timing() : &camera_perception.frame_processing(),
        observations ? nullptr : &camera_perception.fit(),
        &aims.search_timing(),
        &aims.certify_timing(),
    };
    static_assert(std::size(timings) <= parry::ctl::kMaxTimings);
    for (const parry::daemon::TimingStat* t : timings) {
        if (t != nullptr) (void)s.add_timing(*t);
    }
}

// Activate: every module built and every device opened (EGM, CAN, camera or test input, ctl
// socket, recorders), memory locked, the stop signals blocked. 0, or the exit status; nothing
// runs yet.
int activate(const Arguments& a, std::uint64_t hash, Daemon& d) {
    const bool continuous = g_cell.perception.mode == parry::InterceptMode::kContinuous;
    static parry::SimClockReader sim_clock_reader;
    if (a.sim_clock != nullptr) {
        if (!a.dev || a.observations == nullptr) {
            LoggerModule::line(LogLevel::kError,
                               "--sim-clock %s: only in development mode with --observations "
                               "(simulated time is for lock-step tests; the camera runs on the wall clock)",
                               a.sim_clock);
            return 1;
        }
        parry::SimClockStatus opened = sim_clock_reader.open(a.sim_clock);
        for (int attempt = 0; opened != parry::SimClockStatus::kOk && attempt < 200; ++attempt) {
            const timespec pause{0, 50000000};  // the simulator may start after parryd
            ::nanosleep(&pause, nullptr);
            opened = sim_clock_reader.open(a.sim_clock);
        }
        if (opened != parry::SimClockStatus::kOk) {
            LoggerModule::line(LogLevel::kError, "--sim-clock %s: %s (is parry-sim run --clock-shm %s running?)",
                               a.sim_clock, parry::sim_clock_status_name(opened), a.sim_clock);
            return 1;
        }
        parry::use_sim_clock(&sim_clock_reader);
        LoggerModule::line(LogLevel::kNotice, "clock: simulated time from %s (development mode)", a.sim_clock);
    }
    g_handoffs.start_time = parry::daemon::monotonic_now();
    g_handoffs.allocations_after_init = &parry::daemon::alloc_guard_count;
    const parry::EgmLinkError link = g_link.init(g_cell.egm);
    if (link != parry::EgmLinkError::kOk) {
        LoggerModule::line(LogLevel::kError, "EGM link %s:%d: %s (errno %d)", g_cell.egm.listen_address,
                           g_cell.egm.port, parry::egm_link_error_name(link), g_link.last_errno());
        return 1;
    }
    LoggerModule::line(LogLevel::kInfo, "EGM: listening on %s:%u for robot %s, lookahead %.3f s, watchdog %d cycles",
                       g_cell.egm.listen_address, g_link.local_port(), g_cell.egm.robot_address, g_cell.egm.lookahead,
                       g_cell.egm.watchdog_cycles);
    char why[256] = "";
    if (!g_systemd.init(why, sizeof why)) {
        LoggerModule::line(LogLevel::kError, "systemd: %s", why);
        return 1;
    }

    parry::daemon::ControlConfig control_config;
    control_config.home = g_cell.robot.home;
    control_config.limits = g_cell.robot.limits;
    control_config.lookahead = g_cell.egm.lookahead;
    control_config.egm_lag = g_cell.egm.lookahead;
    control_config.watchdog_cycles = g_cell.egm.watchdog_cycles;
    control_config.cycle_budget = g_cell.realtime.cycle_budget;
    control_config.perception_timeout = g_cell.realtime.perception_timeout;
    control_config.can_enable_timeout = g_cell.can.enable_timeout;
    control_config.continuous = continuous;
    // Clearance beyond the cell's margins, as the table's planner requires of its trajectories.
    static const parry::execute::CollisionCertifier certifier(g_collision, 1e-3, g_cell.robot.limits.velocity);
    static parry::daemon::ControlModule control(control_config, g_link, g_table, g_commits, g_aims, certifier,
                                                g_throw_results, g_handoffs);
    static parry::daemon::CanModule can(g_cell.can, g_handoffs, g_throw_results, control.counters(),
                                        control.egm_counters());
    if (const parry::can::LinkResult opened = can.open(why, sizeof why); !opened.ok()) {
        if (g_cell.can.required) {
            LoggerModule::line(LogLevel::kError, "%s: [can] required = true: refusing to start", why);
            return 1;
        }
        LoggerModule::line(LogLevel::kWarning,
                           "%s: [can] is optional: running without the bus, enable taken as present", why);
    } else {
        LoggerModule::line(LogLevel::kInfo, "CAN: %s open, enable timeout %.3f s", g_cell.can.interface,
                           g_cell.can.enable_timeout);
    }
    static parry::TableQuery query(g_table);
    static parry::daemon::ObservationInput observation_input(query, g_commits, g_handoffs, control_config.egm_lag);
    static parry::daemon::PerceptionModule camera_perception(g_cell, g_table, g_commits, g_aims, certifier, g_handoffs);
    static parry::daemon::AimSender observation_aims(g_cell, g_table, certifier, g_aims, g_handoffs,
                                                     observation_input.log());
    if (continuous) observation_input.set_aim_sender(&observation_aims);
    // Predictions are logged before the transitions they cause: the perception ring in use first.
    register_status_sources(control, can, observation_input, observation_aims, camera_perception,
                            a.observations != nullptr);
    static parry::daemon::LoggerModule logger(
        g_handoffs, g_status_sources, control.state_machine().log(), control.log(),
        a.observations != nullptr ? observation_input.log() : camera_perception.log(), control.samples());
    logger.add_log(can.log());
    logger.watch_table(g_table, hash, g_cell.realtime.table_check_period);
    logger.set_notifier(g_systemd);
    if (a.observations != nullptr && !observation_input.open(a.observations, why, sizeof why)) {
        LoggerModule::line(LogLevel::kError, "observations: %s", why);
        return 1;
    }
    // Without the test input, the camera of [camera]. In production a camera that cannot be
    // opened refuses the start; in development mode the perception thread keeps retrying it
    // (a camera plugged in, a simulator started later).
    if (a.observations == nullptr) {
        d.camera = camera_perception.init(why, sizeof why);
        const bool opened = d.camera && camera_perception.open_source(why, sizeof why);
        if (opened && why[0] != '\0') LoggerModule::line(LogLevel::kWarning, "camera: %s", why);
        if (d.camera && !opened) {
            if (!a.dev) {
                LoggerModule::line(LogLevel::kError, "camera: %s (production mode: refusing to start)", why);
                return 1;
            }
            LoggerModule::line(LogLevel::kWarning, "camera: %s: retrying every 0.5 s (development mode)", why);
        } else if (!d.camera) {
            if (!a.dev) {
                LoggerModule::line(LogLevel::kError, "camera: %s (production mode: refusing to start)", why);
                return 1;
            }
            LoggerModule::line(LogLevel::kWarning, "camera: %s: running without perception (development mode)", why);
        }
    }
    static parry::daemon::FrameRecorder recorder(g_handoffs);
    if (d.camera && a.record_frames_dir != nullptr) {
        using Setup = parry::daemon::FrameRecorder::Setup;
        const Setup setup = recorder.init(a.record_frames_dir, a.record_seconds, g_cell.camera, why, sizeof why);
        if (setup == Setup::kFailed) {
            LoggerModule::line(LogLevel::kError, "%s", why);
            return 1;
        }
        LoggerModule::line(setup == Setup::kReady ? LogLevel::kNotice : LogLevel::kWarning, "%s", why);
        camera_perception.set_recorder(&recorder);
        g_status_sources.recorder = &recorder.counters();
        g_status_sources.record_intake = &recorder.intake_counters();
        logger.add_log(recorder.log());
    } else if (a.record_frames_dir != nullptr) {
        LoggerModule::line(LogLevel::kWarning, "--record-frames %s: no camera perception, nothing is recorded",
                           a.record_frames_dir);
    }
    if (!logger.open_ctl(a.socket_path, why, sizeof why)) {
        if (!a.dev) {
            LoggerModule::line(LogLevel::kError, "%s (production mode: refusing to start)", why);
            return 1;
        }
        LoggerModule::line(LogLevel::kWarning, "%s: running without parryctl (--dev)", why);
    }
    if (a.record_dir != nullptr) logger.set_record_dir(a.record_dir);

    if (!parry::daemon::lock_memory(why, sizeof why)) {
        if (!a.dev) {
            LoggerModule::line(LogLevel::kError, "%s: production mode needs locked memory; refusing to start", why);
            return 1;
        }
        LoggerModule::line(LogLevel::kWarning, "%s: continuing unlocked (--dev)", why);
    }

    sigemptyset(&d.signals);
    sigaddset(&d.signals, SIGINT);
    sigaddset(&d.signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &d.signals, nullptr);
    d.logger = &logger;
    d.control = &control;
    d.can = &can;
    d.observation_input = &observation_input;
    d.camera_perception = &camera_perception;
    d.recorder = &recorder;
    d.recording = d.camera && a.record_frames_dir != nullptr;
    return 0;
}

// Starts the threads with the priorities and CPUs of [realtime]; false: parryd refuses to run
// (the threads already started are stopped by deactivate()).
bool start_threads(const Arguments& a, Daemon& d) {
    char why[256] = "";
    bool refuse = false;
    auto start = [&](Daemon::Started& s, void* (*body)(void*), void* module, const parry::daemon::ThreadSpec& spec) {
        bool rt_ok = true;
        if (!parry::daemon::start_thread(s.thread, body, module, spec, rt_ok, why, sizeof why)) {
            LoggerModule::line(LogLevel::kError, "%s", why);
            refuse = true;
            return;
        }
        s.running = true;
        if (!rt_ok) {
            if (a.dev) {
                LoggerModule::line(LogLevel::kWarning, "%s: continuing without real-time scheduling (--dev)", why);
            } else {
                LoggerModule::line(LogLevel::kError,
                                   "%s: production mode needs real-time privileges; refusing to start", why);
                refuse = true;
            }
        }
    };
    const parry::RealtimeConfig& rt = g_cell.realtime;
    start(d.threads[0], &loop_body<parry::daemon::LoggerModule>, d.logger, parry::daemon::logger_thread_spec(rt));
    if (!refuse)
        start(d.threads[1], &loop_body<parry::daemon::ControlModule>, d.control,
              parry::daemon::control_thread_spec(rt));
    if (!refuse && d.can->is_open())
        start(d.threads[2], &loop_body<parry::daemon::CanModule>, d.can, parry::daemon::can_thread_spec(rt));
    if (!refuse && a.observations != nullptr)
        start(d.threads[3], &loop_body<parry::daemon::ObservationInput>, d.observation_input,
              parry::daemon::perception_thread_spec(rt));
    if (!refuse && d.camera)
        start(d.threads[3], &loop_body<parry::daemon::PerceptionModule>, d.camera_perception,
              parry::daemon::perception_thread_spec(rt));
    if (!refuse && d.recording)
        start(d.threads[4], &loop_body<parry::daemon::FrameRecorder>, d.recorder,
              parry::daemon::recorder_thread_spec(rt));
    return !refuse;
}

// Run: READY to systemd, then the threads do the work until SIGINT or SIGTERM.
void run_until_signal(const Arguments& a, const Daemon& d) {
    LoggerModule::line(LogLevel::kNotice, "running: control, %s, %s, logger%s threads; ctl socket %s%s",
                       d.can->is_open() ? "CAN" : "no CAN",
                       a.observations != nullptr ? "perception (test input)"
                       : d.camera                ? "perception (camera)"
                                                 : "no perception",
                       d.recording ? ", recorder" : "", a.socket_path, a.dev ? " (development mode)" : "");
    (void)g_systemd.notify("READY=1");
    int received = 0;
    sigwait(&d.signals, &received);
    LoggerModule::line(LogLevel::kNotice, "signal %d: stopping", received);
    (void)g_systemd.notify("STOPPING=1");
}

// Deactivate: the threads stopped and joined, the logs flushed, the allocation guard read.
// The exit status: 3 if a loop thread allocated, 1 if parryd refused to run, else 0.
int deactivate(Daemon& d, bool started) {
    g_handoffs.stop.store(true);
    for (Daemon::Started& s : d.threads) {
        if (s.running) pthread_join(s.thread, nullptr);
    }
    d.logger->flush();
    const std::uint64_t allocations = parry::daemon::alloc_guard_count();
    if (allocations != 0) {
        LoggerModule::line(LogLevel::kError, "%llu allocations on loop threads after init",
                           static_cast<unsigned long long>(allocations));
        std::free(g_probe_block);
        return 3;
    }
    LoggerModule::line(LogLevel::kInfo, "stopped: 0 allocations on loop threads after init");
    return started ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
    Arguments arguments;
    if (const int status = parse_arguments(argc, argv, arguments); status != 0) return status;
    std::uint64_t hash = 0;
    if (const int status = configure(arguments, hash); status != 0) return status;
    if (arguments.check) return 0;
    std::fflush(stdout);
    static Daemon daemon;
    if (const int status = activate(arguments, hash, daemon); status != 0) return status;
    const bool started = start_threads(arguments, daemon);
    if (started) run_until_signal(arguments, daemon);
    return deactivate(daemon, started);
}
