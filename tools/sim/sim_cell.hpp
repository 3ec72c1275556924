#pragma once
// The simulated cell's physical world, one EGM cycle at a time: the emulated EGM control law
// (egm_motion.hpp) turning the sensor's references into a motor reference, the arm following it,
// the ball flying under gravity and drag (ball_flight.hpp), MuJoCo for contacts (sim_model.hpp's
// explicit pairs) and dynamics, the referee (adjudicator.hpp). No sockets, no clocks: the caller
// (sim_runner.hpp) decides when a cycle runs and what the sensor answered, which is what makes
// lock-step runs deterministic.
//
// Two arm models:
//   physical   (default) MuJoCo steps the arm (mj_step at kPhysicsStep) under the joint torques
//              of the IRC5-like servo (joint_servo.hpp) that tracks the motor reference within
//              the drives' torque limits and against their friction ([robot.drives]); the
//              URDF's inertials plus the shield. The joint torques reported are the drives'.
//              The arm's contacts with the world and itself push it. Tracking error beyond the
//              drives' tracking_limit is a supervision error: the controller stops (motors
//              off, brakes on, the arm held where it is), as an IRC5 would, and stays stopped.
//   kinematic  the joints ARE the motor reference (a servo that tracks exactly); the torques
//              that motion needs come from inverse dynamics (mj_inverse); contacts exert no
//              force. The model before the drives existed, kept for comparison.
// The balls (one, or up to kMaxBalls for volleys: SimModel's ball bodies) each have their own
// flight, referee, impact and plate crossing; they pass through each other. Each follows the arm
// model:
//   physical   a MuJoCo free body (0.1 kg, [ball] radius) under gravity and the drag of
//              ball_flight.hpp (an external force, xfrc_applied), bouncing off the shield, the arm,
//              the pole, the pedestal and the floor by [ball] restitution and friction
//              (ball_contact.hpp; the world steps kBallContactSubsteps times finer while the
//              ball is near a contact); it pushes the arm as the arm pushes it. The referee's
//              rule is kPhysical (adjudicator.hpp): where the ball goes decides.
//   kinematic  the ball flies the drag flight of ball_flight.hpp (RK4) through everything, put
//              into MuJoCo only for the contact detection; the first touch of the shield decides
//              (kFirstTouch). The model before the physical ball, kept for comparison.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "parry/egm_messages.hpp"
#include "sim/adjudicator.hpp"
#include "sim/egm_motion.hpp"
#include "sim/joint_servo.hpp"
#include "sim/launcher.hpp"
#include "sim/plate_crossing.hpp"
#include "sim/sim_model.hpp"

namespace parry::sim {

inline constexpr double kEgmCycle = 0.004;  // s (egm.md §2.2)
inline constexpr int kStepsPerCycle = 4;    // physics steps of kPhysicsStep per EGM cycle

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

enum class ArmModel : std::uint8_t { kPhysical = 0, kKinematic = 1 };

// What the physical ball did to the arm in one throw (all zero for the kinematic ball).
struct BallImpact {
    // N s, world: the ball's contact forces on the shield, integrated over the throw.
    Eigen::Vector3d shield_impulse = Eigen::Vector3d::Zero();
    // Nm: the largest |torque| about each joint from the ball's contact forces on the arm
    // (shield and links), J_contact^T F, over the throw's physics steps.
    JointVector peak_torque = JointVector::Zero();
    bool rebounded = false;                              // the ball touched the shield and left it
    Eigen::Vector3d incoming = Eigen::Vector3d::Zero();  // m/s, world: the step before its first shield touch
    Eigen::Vector3d rebound = Eigen::Vector3d::Zero();   // m/s, world: the first step after that touch ended
    // The unit rebound direction (zero if it never rebounded).
    [[nodiscard]] Eigen::Vector3d rebound_direction() const;
    // rad between the incoming and the rebound direction: pi straight back; NaN if no rebound.
    [[nodiscard]] double rebound_angle() const;
};

// Why the simulated controller stopped (stopped == false: it runs).
struct ControllerStop {
    bool stopped = false;
    double time = 0.0;   // s
    int joint = -1;      // 0..5
    double error = 0.0;  // rad, reference minus measured position
    double limit = 0.0;  // rad, the drive's tracking_limit
    [[nodiscard]] std::string describe() const;
};

// Empty if `cell` can have the physical arm, else why not (no [robot.drives]).
[[nodiscard]] std::string physical_arm_missing(const CellSetup& cell);

class SimCell {
public:
    // The physical model needs the cell's [robot.drives] (physical_arm_missing(); else throws
    // std::invalid_argument).
    SimCell(const CellSetup& cell, SimModel& model, const EgmMotionConfig& motion, ArmModel arm = ArmModel::kPhysical);

    [[nodiscard]] double time() const { return static_cast<double>(step_) * kPhysicsStep; }
    [[nodiscard]] long cycle() const { return step_ / kStepsPerCycle; }

    // The EgmRobot of the current cycle: feedback (measured joints) and planned (the reference in
    // force), in degrees, stamped with time(); motors on, MCI and RAPID running (once stopped:
    // motors off, MCI error, RAPID stopped).
    [[nodiscard]] EgmRobot robot_message() const;

    // A sensor reply answering the EgmRobot of `answered_time`. False (and nothing applied) if it
    // has no 6-joint planned position or a speedRef of another size. Ignored once stopped.
    bool apply_sensor(const EgmSensor& sensor, double answered_time);

    // Runs one EGM cycle (kStepsPerCycle physics steps).
    void advance_cycle();

    // Ball `ball` (0..ball_count()-1) leaves the launcher now; clears its referee, impact and plate
    // crossing. Ball 0 opens a new throw window: the arm's contacts, torque sums and peak
    // utilization are cleared too (the later balls of a volley add to its window).
    void launch(const Throw& t, int ball = 0);
    // The ball is taken out of the scene (after its throw was decided).
    void park_ball(int ball = 0);
    [[nodiscard]] int ball_count() const { return static_cast<int>(balls_.size()); }
    [[nodiscard]] bool ball_in_flight(int ball = 0) const { return slot(ball).in_flight; }
    [[nodiscard]] bool any_ball_in_flight() const;
    [[nodiscard]] const BallState& ball(int ball = 0) const { return slot(ball).state; }

    [[nodiscard]] const Adjudicator& adjudicator(int ball = 0) const { return slot(ball).referee; }
    [[nodiscard]] const BallImpact& impact(int ball = 0) const { return slot(ball).impact; }
    [[nodiscard]] PlateCrossing plate_crossing(int ball = 0) const { return slot(ball).plate_crossing.result(); }
    [[nodiscard]] const RobotContacts& contacts() const { return contacts_; }
    [[nodiscard]] const TorqueSums& torques() const { return torques_; }
    // The EGM layer: the reference in force and the motor reference it generates.
    [[nodiscard]] const EgmMotion& motion() const { return motion_; }
    [[nodiscard]] ArmModel arm() const { return arm_; }
    // The arm as measured (kinematic model: the motor reference itself).
    [[nodiscard]] const JointVector& joints() const { return arm_ == ArmModel::kPhysical ? q_ : motion_.position(); }
    [[nodiscard]] const JointVector& joint_speeds() const {
        return arm_ == ArmModel::kPhysical ? qd_ : motion_.velocity();
    }
    // Motor reference minus measured position (rad); zero in the kinematic model.
    [[nodiscard]] JointVector tracking_error() const { return motion_.position() - joints(); }
    // The drives' torques of the last physics step (physical model), Nm.
    [[nodiscard]] const JointVector& drive_torque() const { return torque_; }
    [[nodiscard]] const ControllerStop& stop() const { return stop_; }
    [[nodiscard]] double peak_utilization() const { return peak_utilization_; }
    [[nodiscard]] const SimModel& model() const { return model_; }

    // Writes the current arm and ball state into MuJoCo's qpos/qvel (for rendering).
    void sync_model();

private:
    // One ball: its state and everything judged about it.
    struct BallSlot {
        BallState state;
        Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
        bool in_flight = false;
        Adjudicator referee;
        BallImpact impact;
        bool on_shield = false;  // the last step's contact detection found it on the shield
        PlateCrossingTracker plate_crossing;
    };
    // What one physics step's contact detection found a ball touching.
    struct BallTouches {
        bool shield = false;
        bool arm = false;
        bool fixed = false;  // the floor, the pedestal or an obstacle
    };
    [[nodiscard]] const BallSlot& slot(int ball) const { return balls_[static_cast<std::size_t>(ball)]; }
    void physics_step();
    void step_physical_world();
    void apply_drives_and_drag();
    [[nodiscard]] bool ball_near_contact() const;
    void add_ball_contact_forces(double dt);
    void place_ball(int ball);
    void supervise();
    void detect_contacts(BallTouches* touches);
    void track_rebound(BallSlot& b, const Eigen::Vector3d& velocity_before, bool on_shield);
    void step_plate_crossing(BallSlot& b);
    void accumulate_torques();
    void accumulate_drive_torques();
    [[nodiscard]] JointVector gravity_torque() const;

    const CellSetup& cell_;
    SimModel& model_;
    EgmMotion motion_;
    ArmModel arm_;
    JointServo servo_;
    JointVector q_;  // physical model: measured joints
    JointVector qd_ = JointVector::Zero();
    JointVector torque_ = JointVector::Zero();
    JointVector gravity_ = JointVector::Zero();  // static gravity torque at the state torque_ was computed for
    ControllerStop stop_;
    mutable std::vector<mjtNum> jacobian_;  // 3 x nv, scratch of gravity_torque() and add_ball_contact_forces()
    double drag_;
    long step_ = 0;
    std::vector<BallSlot> balls_;  // one per ball body of the model
    RobotContacts contacts_;
    TorqueSums torques_;
    double peak_utilization_ = 0.0;
    std::vector<int> role_of_geom_pair_;  // ngeom x ngeom -> PairRole or -1
};

}  // namespace parry::sim
