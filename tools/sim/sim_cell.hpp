#pragma once
// The simulated cell's physical world, one EGM cycle at a time: the arm driven by the emulated
// EGM control law (egm_motion.hpp), the ball flying under gravity and drag (ball_flight.hpp),
// MuJoCo for contacts (sim_model.hpp's explicit pairs) and inverse dynamics, the referee
// (adjudicator.hpp). No sockets, no clocks: the caller (sim_runner.hpp) decides when a cycle
// runs and what the sensor answered, which is what makes lock-step runs deterministic.
//
// Why kinematic driving (qpos/qvel set from the control law, torques from mj_inverse) rather than
// MuJoCo servo actuators: the IRC5's servo tracks its speed reference far faster than EGM's
// position loop, so what EGM documents — and what decides whether the shield is in time — is the
// reference-level law, which is reproduced exactly here; servo actuators would add a second,
// invented loop with its own lag and overshoot. mj_inverse then gives the joint torques that
// motion needs (rigid-body dynamics of the URDF's inertials + shield), the figure the paper
// reports (RMS joint torque). Contacts are detected (and recorded) but exert no force: the arm
// cannot be pushed, and the ball is kinematic too (the throw is decided at its first touch).
#include <array>
#include <string>
#include <vector>

#include "parry/egm_messages.hpp"
#include "sim/adjudicator.hpp"
#include "sim/egm_motion.hpp"
#include "sim/launcher.hpp"
#include "sim/plate_crossing.hpp"
#include "sim/sim_model.hpp"

namespace parry::sim {

inline constexpr double kEgmCycle = 0.004;  // s (egm.md §2.2)
inline constexpr int kStepsPerCycle = 4;     // physics steps of kPhysicsStep per EGM cycle

// Contacts of the arm (shield included) with the world and itself, counted in physics steps.
struct RobotContacts {
    long self_steps = 0;
    long floor_steps = 0;
    long pedestal_steps = 0;
    long obstacle_steps = 0;
    std::string first;  // "link_3_0 vs obstacle_0", the first pair seen
    [[nodiscard]] long total() const { return self_steps + floor_steps + pedestal_steps + obstacle_steps; }
};

// Sums of squared joint torques (Nm^2) over physics steps: the inverse dynamics of the arm's
// motion with gravity (total) and without it (dynamic: total minus the static gravity torque at
// the same pose).
struct TorqueSum {
    JointVector total = JointVector::Zero();
    JointVector dynamic = JointVector::Zero();
    long samples = 0;
    void add(const JointVector& with_gravity, const JointVector& gravity);
    [[nodiscard]] JointVector rms_total() const;
    [[nodiscard]] JointVector rms_dynamic() const;
};

// Per throw: over every step since launch, and over the steps in which the arm moved (some joint
// faster than kMovingSpeed): the execution, the window the paper's RMS torques describe.
inline constexpr double kMovingSpeed = 0.01;  // rad/s, the runner's "at rest" speed too
struct TorqueSums {
    TorqueSum throw_window;
    TorqueSum moving;
};

class SimCell {
public:
    SimCell(const CellSetup& cell, SimModel& model, const EgmMotionConfig& motion);

    [[nodiscard]] double time() const { return static_cast<double>(step_) * kPhysicsStep; }
    [[nodiscard]] long cycle() const { return step_ / kStepsPerCycle; }

    // The EgmRobot of the current cycle: feedback (measured joints) and planned (the reference in
    // force), in degrees, stamped with time(); motors on, MCI and RAPID running.
    [[nodiscard]] EgmRobot robot_message() const;

    // A sensor reply answering the EgmRobot of `answered_time`. False (and nothing applied) if it
    // has no 6-joint planned position or a speedRef of another size.
    bool apply_sensor(const EgmSensor& sensor, double answered_time);

    // Runs one EGM cycle (kStepsPerCycle physics steps).
    void advance_cycle();

    // The ball leaves the launcher now; clears the throw's referee, contacts and torque sums.
    void launch(const Throw& t);
    // The ball is taken out of the scene (after its throw was decided).
    void park_ball();
    [[nodiscard]] bool ball_in_flight() const { return ball_in_flight_; }
    [[nodiscard]] const BallState& ball() const { return ball_; }

    [[nodiscard]] const Adjudicator& adjudicator() const { return adjudicator_; }
    [[nodiscard]] PlateCrossing plate_crossing() const { return plate_crossing_.result(); }
    [[nodiscard]] const RobotContacts& contacts() const { return contacts_; }
    [[nodiscard]] const TorqueSums& torques() const { return torques_; }
    [[nodiscard]] const EgmMotion& motion() const { return motion_; }
    [[nodiscard]] double peak_utilization() const { return peak_utilization_; }
    [[nodiscard]] const SimModel& model() const { return model_; }

    // Writes the current arm and ball state into MuJoCo's qpos/qvel (for rendering).
    void sync_model();

private:
    void physics_step();
    void detect_contacts(bool& ball_shield, bool& ball_arm);
    void step_plate_crossing();
    void accumulate_torques();

    const CellSetup& cell_;
    SimModel& model_;
    EgmMotion motion_;
    double drag_;
    long step_ = 0;
    BallState ball_;
    Eigen::Vector3d ball_acceleration_ = Eigen::Vector3d::Zero();
    bool ball_in_flight_ = false;
    Adjudicator adjudicator_;
    PlateCrossingTracker plate_crossing_;
    RobotContacts contacts_;
    TorqueSums torques_;
    double peak_utilization_ = 0.0;
    std::vector<int> role_of_geom_pair_;  // ngeom x ngeom -> PairRole or -1
};

}  // namespace parry::sim
