#pragma once
// The identification session of parry-calib limits: it is the EGM sensor, answering every
// EgmRobot of the controller with a joint reference (and speedRef), and streams the plan of
// limits_identify.hpp: to each excitation pose, then per joint the excursions, acceleration
// stepped up by kLevelRatio from kFirstLevel until one fails (tracking error beyond the
// tolerance), then refined between the last level that passed and the first that failed. It
// never goes past a level that failed, and between excursions the arm rests at the pose; at the
// end it goes back to where the session found it. An
// excursion during which any joint's tracking error passes kAbortTolerances of its tolerances
// (the excited joint loads the others) is ended: the arm is brought to rest from where it is and
// how it moves (at the last level that passed), then back to the pose slowly.
//
// Each excursion goes out and back one way from the pose (up if its sweep stays inside the joint
// limits and clear of collisions by the cell's collision model, else down): that is motion and
// acceleration both ways. It stops, with the arm at rest and held, when the controller does not
// answer or reports motors off or EGM not running (a supervision stop), and refuses to start when
// a pose or both of an excursion's ways are out of reach (checked for the whole plan before the
// first motion).
#include <functional>
#include <string>
#include <vector>

#include "calib/limits_identify.hpp"
#include "parry/egm_messages.hpp"

namespace parry::calib {

inline constexpr double kFirstLevel = 5.0;  // rad/s^2
inline constexpr double kLevelRatio = 1.25;
inline constexpr int kRefinements = 3;           // bisections (geometric) after the first failure
inline constexpr double kAbortTolerances = 2.0;  // an excursion brakes when its error passes 2 tolerances

// The controller, one EGM cycle at a time: the newest EgmRobot (false: none came), the reply.
class ControllerLink {
public:
    virtual ~ControllerLink() = default;
    virtual bool receive(EgmRobot& robot) = 0;
    virtual void reply(const EgmSensor& sensor) = 0;
};

struct LimitsPlan {
    std::vector<int> joints;  // 0..5
    std::vector<int> poses;   // indices into excitation_poses()
    double margin = 0.8;      // the written limits: margin x the largest acceleration that passed
};

struct JointResult {
    int joint = 0;
    bool identified = false;  // some level passed at every pose
    bool capped = false;      // a lower bound: at the pose that bounds it no level failed up to the excitation's reach
    double acceleration = 0.0;     // rad/s^2: the largest that passed at every pose
    std::vector<double> per_pose;  // the same per pose (0: none passed)
    std::vector<bool> capped_at;   // per pose: no level failed there
    std::string note;
};

struct LimitsResult {
    bool ok = false;
    std::string error;  // why the session stopped early
    std::vector<Excursion> excursions;
    std::vector<JointResult> joints;
    double lookahead = 0.0;  // s, median lag of the measured joint behind the streamed reference
};

class LimitsSession {
public:
    LimitsSession(const CellSetup& cell, ControllerLink& link, const sim::EgmMotionConfig& egm);
    [[nodiscard]] LimitsResult run(const LimitsPlan& plan);
    // Called after every excursion (progress lines).
    std::function<void(const Excursion&)> on_excursion;

private:
    // An excursion's watch: the EGM layer's motion of what was sent (with the lag measured last),
    // against the measured joints; any beyond its abort_error and the reference brakes to rest.
    struct Watch {
        int joint;
        JointVector abort_error;   // rad
        double safe_acceleration;  // rad/s^2, the brake's: the last level that passed
        sim::EgmMotion model;
        bool aborted = false;
        JointVector stopped_at = JointVector::Zero();
    };
    bool stream_rest_to_rest(const JointVector& from, const JointVector& to, double velocity_scale, double acceleration,
                             double jerk, std::vector<Sample>* record);
    // An excursion's motion: the watched joint along `legs`, the others held at q.
    bool stream_excursion(const ExcursionLegs& legs, const JointVector& q, std::vector<Sample>* record, Watch& watch);
    bool hold(const JointVector& q, double seconds, std::vector<Sample>* record);
    bool cycle(const JointVector& reference, const JointVector& speed, std::vector<Sample>* record);
    bool excursion(int joint, int pose, const JointVector& q, double acceleration, int direction,
                   double safe_acceleration, Excursion& out);
    // Why the excursion of `joint` from `pose` in `direction` (+-1) is out of reach ("": it is not).
    [[nodiscard]] std::string sweep_problem(const JointVector& pose, int joint, int direction) const;
    // Each planned (pose, joint) gets the direction its excursion can go (up first); else why not.
    [[nodiscard]] std::string plan_directions(const LimitsPlan& plan);

    const CellSetup& cell_;
    ControllerLink& link_;
    sim::EgmMotionConfig egm_;
    std::vector<ExcitationPose> poses_;
    std::vector<int> direction_;  // per pose x joint: +1, -1 (0: not planned)
    JointVector measured_ = JointVector::Zero();
    std::string error_;
    double lag_estimate_ = 0.016;  // s, the EGM layer's lag as the last passed excursion measured it
};

}  // namespace parry::calib
