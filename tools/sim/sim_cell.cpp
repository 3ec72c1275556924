#include "sim/sim_cell.hpp"

#include <cmath>

namespace parry::sim {

namespace {
const Eigen::Vector3d kParked(50.0, 50.0, 50.0);  // m, far from everything (sim_model.cpp)

std::uint64_t whole_seconds(double t) { return static_cast<std::uint64_t>(std::floor(t)); }
}  // namespace

void TorqueSum::add(const JointVector& with_gravity, const JointVector& gravity) {
    total += with_gravity.cwiseAbs2();
    dynamic += (with_gravity - gravity).cwiseAbs2();
    ++samples;
}
JointVector TorqueSum::rms_total() const {
    return samples > 0 ? JointVector((total / static_cast<double>(samples)).cwiseSqrt()) : JointVector::Zero();
}
JointVector TorqueSum::rms_dynamic() const {
    return samples > 0 ? JointVector((dynamic / static_cast<double>(samples)).cwiseSqrt()) : JointVector::Zero();
}

SimCell::SimCell(const CellSetup& cell, SimModel& model, const EgmMotionConfig& motion)
    : cell_(cell),
      model_(model),
      motion_(motion, cell.config.robot.home),
      drag_(drag_constant(cell.config.ball_radius, kBallMass)),
      adjudicator_(cell.config.domes),
      plate_crossing_(cell.config.shield.side, cell.config.ball_radius) {
    ball_.position = kParked;
    const mjModel* m = model_.model();
    role_of_geom_pair_.assign(static_cast<std::size_t>(m->ngeom * m->ngeom), -1);
    for (int i = 0; i < m->npair; ++i) {
        const int a = m->pair_geom1[i];
        const int b = m->pair_geom2[i];
        const int role = static_cast<int>(model_.pair_role(i));
        role_of_geom_pair_[static_cast<std::size_t>(a * m->ngeom + b)] = role;
        role_of_geom_pair_[static_cast<std::size_t>(b * m->ngeom + a)] = role;
    }
    sync_model();
}

EgmRobot SimCell::robot_message() const {
    EgmRobot r;
    const double t = time();
    r.has_header = true;
    r.header.has_seqno = true;
    r.header.seqno = static_cast<std::uint32_t>(cycle() + 1);
    r.header.has_tm = true;
    r.header.tm = static_cast<std::uint32_t>(std::llround(t * 1000.0));
    r.header.has_mtype = true;
    r.header.mtype = EgmMessageType::kData;
    const EgmClock clock{whole_seconds(t), static_cast<std::uint64_t>(std::llround((t - std::floor(t)) * 1e6))};
    r.has_feedback = true;
    r.feedback.has_joints = true;
    r.feedback.joints = egm_joints_to_degrees(motion_.position());
    r.feedback.has_time = true;
    r.feedback.time = clock;
    r.has_planned = true;
    r.planned.has_joints = true;
    r.planned.joints = egm_joints_to_degrees(motion_.reference());
    r.planned.has_time = true;
    r.planned.time = clock;
    r.has_motor_state = true;
    r.motor_state = EgmMotorState::kOn;
    r.has_mci_state = true;
    r.mci_state = EgmMciState::kRunning;
    r.has_mci_convergence_met = true;
    r.mci_convergence_met = false;
    r.has_rapid_exec_state = true;
    r.rapid_exec_state = EgmRapidExecState::kRunning;
    r.has_utilization_rate = true;
    r.utilization_rate = motion_.utilization();
    return r;
}

bool SimCell::apply_sensor(const EgmSensor& sensor, double answered_time) {
    JointVector position;
    if (!sensor.has_planned || !sensor.planned.has_joints || !egm_joints_to_radians(sensor.planned.joints, position)) {
        return false;
    }
    JointVector speed = JointVector::Zero();
    if (sensor.has_speed_ref && sensor.speed_ref.has_joints && !egm_joints_to_radians(sensor.speed_ref.joints, speed)) {
        return false;
    }
    if (!position.allFinite() || !speed.allFinite()) return false;
    motion_.add_reference(answered_time, position, speed);
    return true;
}

void SimCell::launch(const Throw& t) {
    ball_ = t.launch;
    ball_acceleration_ = ball_acceleration(ball_.velocity, drag_);
    ball_in_flight_ = true;
    adjudicator_.reset();
    plate_crossing_.reset();
    contacts_ = RobotContacts{};
    torques_ = TorqueSums{};
    peak_utilization_ = 0.0;
}

void SimCell::park_ball() {
    ball_in_flight_ = false;
    ball_ = BallState{};
    ball_.position = kParked;
    ball_acceleration_.setZero();
}

void SimCell::advance_cycle() {
    for (int i = 0; i < kStepsPerCycle; ++i) physics_step();
}

void SimCell::sync_model() {
    mjData* d = model_.data();
    for (int j = 0; j < kJointCount; ++j) {
        d->qpos[model_.joint_qpos[j]] = motion_.position()[j];
        d->qvel[model_.joint_dof[j]] = motion_.velocity()[j];
        d->qacc[model_.joint_dof[j]] = motion_.acceleration()[j];
    }
    double* q = d->qpos + model_.ball_qpos;
    q[0] = ball_.position.x();
    q[1] = ball_.position.y();
    q[2] = ball_.position.z();
    q[3] = 1.0;
    q[4] = q[5] = q[6] = 0.0;
    double* v = d->qvel + model_.ball_dof;
    double* a = d->qacc + model_.ball_dof;
    for (int k = 0; k < 3; ++k) {
        v[k] = ball_.velocity[k];
        v[k + 3] = 0.0;
        a[k] = ball_acceleration_[k];
        a[k + 3] = 0.0;
    }
}

void SimCell::physics_step() {
    const double t = time();
    motion_.step(t, kPhysicsStep);
    peak_utilization_ = std::max(peak_utilization_, motion_.utilization());
    if (ball_in_flight_) {
        ball_ = ball_step(ball_, kPhysicsStep, drag_);
        ball_acceleration_ = ball_acceleration(ball_.velocity, drag_);
    }
    ++step_;
    sync_model();
    mj_kinematics(model_.model(), model_.data());
    bool ball_shield = false;
    bool ball_arm = false;
    detect_contacts(ball_shield, ball_arm);
    if (ball_in_flight_) {
        (void)adjudicator_.step(time(), ball_.position, ball_shield, ball_arm);
        step_plate_crossing();
    }
    accumulate_torques();
}

void SimCell::step_plate_crossing() {
    const mjData* d = model_.data();
    const int g = model_.shield_geom;
    Eigen::Matrix3d axes;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) axes(r, c) = d->geom_xmat[9 * g + 3 * r + c];  // row-major
    const Eigen::Vector3d box_centre(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    plate_crossing_.step(time(), ball_.position, box_centre + 0.5 * cell_.config.shield.thickness * axes.col(2), axes);
}

void SimCell::detect_contacts(bool& ball_shield, bool& ball_arm) {
    const mjModel* m = model_.model();
    mjData* d = model_.data();
    mj_collision(m, d);
    bool counted[4] = {};
    for (int i = 0; i < d->ncon; ++i) {
        const mjContact& c = d->contact[i];
        if (c.dist > 0.0) continue;
        const int role = role_of_geom_pair_[static_cast<std::size_t>(c.geom1 * m->ngeom + c.geom2)];
        switch (static_cast<PairRole>(role)) {
            case PairRole::kBallShield: ball_shield = true; break;
            case PairRole::kBallRobot: ball_arm = true; break;
            case PairRole::kBallStatic: break;
            case PairRole::kSelf:
            case PairRole::kFloor:
            case PairRole::kPedestal:
            case PairRole::kObstacle: {
                const int k = role - static_cast<int>(PairRole::kSelf);
                if (!counted[k]) {
                    counted[k] = true;
                    long* steps[4] = {&contacts_.self_steps, &contacts_.floor_steps, &contacts_.pedestal_steps,
                                      &contacts_.obstacle_steps};
                    ++*steps[k];
                }
                if (contacts_.first.empty()) {
                    contacts_.first = model_.geom_name(c.geom1) + " vs " + model_.geom_name(c.geom2);
                }
                break;
            }
        }
    }
}

void SimCell::accumulate_torques() {
    mjModel* m = model_.model();
    mjData* d = model_.data();
    const int saved_flags = m->opt.disableflags;
    m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT;
    mj_inverse(m, d);
    JointVector total;
    for (int j = 0; j < kJointCount; ++j) total[j] = d->qfrc_inverse[model_.joint_dof[j]];
    // The static gravity torque at this pose: zero speed and acceleration.
    mju_zero(d->qvel, m->nv);
    mju_zero(d->qacc, m->nv);
    mj_inverse(m, d);
    JointVector gravity;
    for (int j = 0; j < kJointCount; ++j) gravity[j] = d->qfrc_inverse[model_.joint_dof[j]];
    m->opt.disableflags = saved_flags;
    sync_model();
    torques_.throw_window.add(total, gravity);
    if (motion_.velocity().cwiseAbs().maxCoeff() > kMovingSpeed) torques_.moving.add(total, gravity);
}

}  // namespace parry::sim
