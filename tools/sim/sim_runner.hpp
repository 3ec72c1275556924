#pragma once
// Runs throws through the simulated cell, EGM cycle by EGM cycle, against an EGM sensor peer
// (parryd over UDP, egm_robot_link.hpp, or an in-process responder), in one of two modes:
//
//   real time  the cycle is paced by the wall clock (clock_nanosleep, absolute deadlines every
//              4 ms, like the IRC5's EGM cycle; a cycle that starts late shifts the schedule
//              instead of bursting to catch up). At the start of cycle n the newest EgmSensor
//              that arrived since cycle n-1 is taken (it answers EgmRobot n-1), then EgmRobot n
//              goes out, then the world advances 4 ms.
//   lock-step  no wall clock: EgmRobot n goes out, the world waits for the reply to it (up to
//              `reply_timeout`, counted as missing after that), then advances 4 ms. Same seed,
//              same deterministic peer: the same outcomes, throw by throw.
// In both modes a reply takes effect `lag` after the EgmRobot it answers (egm_motion.hpp).
//
// A controller that stopped (SimCell's supervision) keeps sending its error state (motors off)
// for `stop_report` s, then stops sending, as the IRC5 ends its EGM session; the run ends there
// (run() returns false, stats().stop says why).
//
// Per throw: wait until the arm rests at home, launch, hand the oracle's prediction to the
// perception sink when it is due (simulated time), run until the throw is decided and the arm
// rests at home again (or a time-out), record the throw. A ball the arm never touched that is
// still undecided half a second after its planned flight time ends pending.
// Volleys (RunConfig::volley, volley.hpp): `throws` counts volleys. A volley starts as a throw
// does; each of its balls is launched at its offset (the first cycle at or after it), told and
// judged on its own (its own ball body and referee), and the volley ends when every ball is
// decided and the arm rests at home (or throw_timeout after its last launch). One record per
// ball; the arm's contacts and torque sums are the volley's, in each of its records.
//
// Where a simulated camera goes: SimRunner::Hooks::after_cycle is called after every cycle with
// the world at the new time (SimCell: ball state, arm state, MuJoCo model/data synced), the
// place to render frames (e.g. every 1/60 s of simulated time) and write detections instead of
// the oracle's line.
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "parry/sim_clock.hpp"
#include "sim/oracle.hpp"
#include "sim/sim_cell.hpp"
#include "sim/volley.hpp"

namespace parry::sim {

// The EGM sensor, as the robot controller sees it.
class EgmPeer {
public:
    virtual ~EgmPeer() = default;
    // Sends one EgmRobot. False on a send error.
    virtual bool send(const EgmRobot& robot) = 0;
    // The newest EgmSensor received within `timeout` s (0: only what is already there). Older
    // ones received in the same call are dropped (the controller reads the newest).
    virtual bool receive_newest(EgmSensor& out, double timeout) = 0;
};

struct RunConfig {
    int throws = 10;
    LaunchDistribution distribution;
    std::uint64_t seed = 1;
    bool lockstep = false;
    double reply_timeout = 1.0;  // s, lock-step wait for a reply
    double warmup = 0.5;         // s of cycles before the first throw (the sensor boots)
    double settle_time = 0.2;    // s at rest at home before the next launch
    // "At rest at home": every joint slower than rest_speed (rad/s) and within home_tolerance
    // (rad) of home. parryd holds the MEASURED position when idle, so after a return the arm
    // stops wherever the lagging loop left it (ThrowRecord::home_error, about 0.01 rad).
    double rest_speed = kMovingSpeed;
    double home_tolerance = 0.05;
    double after_decision = 0.3;  // s of simulated time at least after a throw is decided
    double throw_timeout = 8.0;   // s after launch: the throw ends whatever the arm does
    double stop_report = 0.2;     // s of error-state EgmRobots after the controller stopped
    // Lock-step: wall time the simulator waits after handing the oracle's line to the perception
    // sink before the next EgmRobot, so that parryd has taken it in before that cycle (the same
    // cycle every run, whatever the load), as a deterministic run needs.
    double lockstep_handover = 0.1;
    OracleConfig oracle;
    LaunchFilter launch_filter;  // optional (launcher.hpp)
    VolleyConfig volley;         // size 1: single throws
};

struct ThrowRecord {
    Throw shot;
    int volley = 0;      // 0-based: the volley (single throws: one per throw)
    int ball_index = 0;  // 0-based: the ball's place in its volley, in launch order
    int ball_id = 1;     // 1-based across the run: the oracle line's `ball N`
    // s, launched_at less that of the previous ball of its volley (NaN for the first).
    double interval = std::nan("");
    OraclePrediction prediction;
    Outcome outcome = Outcome::kPending;
    double decided_after = 0.0;  // s after launch
    bool ball_touched_arm = false;
    bool ball_touched_shield = false;
    bool ball_touched_static = false;  // the floor, the pedestal or an obstacle (before the decision)
    double shield_touch_after = -1.0;  // s after launch the ball first touched the shield (-1 never)
    BallImpact impact;                 // the physical ball's impulse, torques and rebound (sim_cell.hpp)
    PlateCrossing plate_crossing;      // where the ball met the shield's plane
    RobotContacts contacts;
    TorqueSums torques;                   // RMS over the throw and over the arm's motion
    double peak_utilization = 0.0;        // %
    bool settled = true;                  // the arm came back to rest at home before throw_timeout
    double moved_max = 0.0;               // rad, largest joint excursion from home during the throw
    double home_error = 0.0;              // rad, largest joint error from home when the throw ended
    double tracking_error_max = 0.0;      // rad, largest servo tracking error during the throw (any joint)
    double decided_tracking_error = 0.0;  // rad, the same at the first shield touch, else at the decision
    double launched_at = 0.0;             // s of simulated time at the launch
    double launched_wall = 0.0;           // s, CLOCK_MONOTONIC at the launch (real time; lock-step: when it ran)
    // The moment of the first shield touch, else of the decision (parry-sim render --joints --ball
    // shows it).
    JointVector decided_joints = JointVector::Zero();        // rad
    Eigen::Vector3d decided_ball = Eigen::Vector3d::Zero();  // world
};

struct RunStats {
    std::uint64_t cycles = 0;
    std::uint64_t sent = 0;
    std::uint64_t replies = 0;      // replies applied
    std::uint64_t missing = 0;      // cycles without a new reply
    std::uint64_t rejected = 0;     // replies without 6 planned joints
    std::uint64_t late_cycles = 0;  // real time: cycles that started half a cycle or more after their deadline
    double max_late = 0.0;          // s, real time: the latest cycle start after its deadline
    double slipped = 0.0;           // s, real time: how far the schedule slipped behind the wall clock
    double sim_time = 0.0;          // s
    double wall_time = 0.0;         // s
    int filtered = 0;               // throws the launch filter rejected (drawn again)
    ControllerStop stop;            // the simulated controller stopped (the run ended there)
};

// Every throw drawn, aimed and predicted before the first cycle (aiming under drag with rejection
// sampling costs milliseconds, far too long between two real-time cycles): the records to fill,
// in launch order, and each one's launch offset (s after its volley's first launch).
struct ThrowPlan {
    std::vector<ThrowRecord> records;
    std::vector<double> offsets;
    int filtered = 0;  // throws the launch filter rejected (drawn again)
};
// The run's throws (config.throws volleys of config.volley.size balls). Throws std::runtime_error
// when the launcher cannot draw one (naming the ball and the volley for volleys).
[[nodiscard]] ThrowPlan plan_throws(const CellConfig& cell, const RunConfig& config);

class SimRunner {
public:
    struct Hooks {
        // The oracle's line, when due (simulated time).
        std::function<void(const std::string& line)> perception;
        // After every cycle (see the file comment).
        std::function<void(const SimCell& cell)> after_cycle;
        // After every throw.
        std::function<void(const ThrowRecord& record)> throw_done;
    };

    SimRunner(const CellSetup& cell, SimCell& world, EgmPeer& peer, const RunConfig& config, Hooks hooks);
    // Publishes the simulated time there every cycle (optional).
    void set_clock(SimClockWriter* clock) { clock_ = clock; }

    // Runs config.throws throws; false if the peer failed to send or the controller stopped
    // (stats tell how far it got, and stats().stop whether it stopped).
    bool run();
    // The same with the throws planned already (plan_throws with this runner's config).
    bool run(const ThrowPlan& plan);

    [[nodiscard]] const std::vector<ThrowRecord>& records() const { return records_; }
    [[nodiscard]] const RunStats& stats() const { return stats_; }

private:
    bool cycle();
    bool at_rest_home() const;
    bool run_until(const std::function<bool()>& done, double max_time);

    const CellSetup& cell_;
    SimCell& world_;
    EgmPeer& peer_;
    // A launched ball of the current volley, followed cycle by cycle.
    struct Flight {
        ThrowRecord record;
        int slot = 0;  // its ball body in the cell
        bool told = false;
        double decided = -1.0;  // s of simulated time, -1: not yet
    };
    void follow(Flight& f);

    RunConfig config_;
    Hooks hooks_;
    SimClockWriter* clock_ = nullptr;
    std::vector<ThrowRecord> records_;
    RunStats stats_;
    double rest_since_ = -1.0;
    double wall_start_ = 0.0;
    double stopped_at_ = -1.0;
    bool have_previous_ = false;
    double previous_time_ = 0.0;
};

}  // namespace parry::sim
