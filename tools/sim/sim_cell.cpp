#include "sim/sim_cell.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "sim/ball_contact.hpp"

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

Eigen::Vector3d BallImpact::rebound_direction() const {
    return rebounded && rebound.norm() > 0.0 ? Eigen::Vector3d(rebound.normalized()) : Eigen::Vector3d::Zero();
}

double BallImpact::rebound_angle() const {
    if (!rebounded || rebound.norm() == 0.0 || incoming.norm() == 0.0) return std::nan("");
    return std::acos(std::clamp(incoming.normalized().dot(rebound.normalized()), -1.0, 1.0));
}

std::string ControllerStop::describe() const {
    if (!stopped) return "running";
    char text[200];
    std::snprintf(text, sizeof text,
                  "supervision: joint %d tracking error %.4f rad beyond its limit %.4f rad at t = %.3f s "
                  "(motors off, the arm held)",
                  joint + 1, error, limit, time);
    return text;
}

std::string physical_arm_missing(const CellSetup& cell) {
    if (cell.config.robot.drives.present) return "";
    return cell.config_path +
           " has no [robot.drives] (torque limits, friction): the physical arm needs them "
           "(board/README.md), or run the kinematic arm (--kinematic)";
}

SimCell::SimCell(const CellSetup& cell, SimModel& model, const EgmMotionConfig& motion, ArmModel arm)
    : cell_(cell),
      model_(model),
      motion_(motion, cell.config.robot.home),
      arm_(arm),
      servo_(cell.config.robot.drives, cell.limits().velocity, model.model()->nv),
      q_(cell.config.robot.home),
      drag_(drag_constant(cell.config.ball_radius, kBallMass)) {
    const RefereeRule rule = arm == ArmModel::kPhysical ? RefereeRule::kPhysical : RefereeRule::kFirstTouch;
    for (int k = 0; k < model_.ball_count; ++k) {
        balls_.push_back(BallSlot{BallState{}, Eigen::Vector3d::Zero(), false, Adjudicator(cell.config.domes, rule),
                                  BallImpact{}, false,
                                  PlateCrossingTracker(cell.config.shield.side, cell.config.ball_radius)});
    }
    if (arm_ == ArmModel::kPhysical) {
        if (const std::string missing = physical_arm_missing(cell); !missing.empty())
            throw std::invalid_argument(missing);
        // The drives' friction, as MuJoCo applies it: damping (implicit in its integrator) and
        // frictionloss (a constraint); their rotors' inertia as the dofs' armature.
        mjModel* mm = model_.model();
        const DriveConfig& drives = cell.config.robot.drives;
        for (int j = 0; j < kJointCount; ++j) {
            mm->dof_damping[model_.joint_dof[j]] = drives.viscous[j];
            mm->dof_frictionloss[model_.joint_dof[j]] = drives.coulomb[j];
            mm->dof_armature[model_.joint_dof[j]] = drives.armature[j];
            model_.data()->qpos[model_.joint_qpos[j]] = q_[j];
            model_.data()->qvel[model_.joint_dof[j]] = 0.0;
        }
    }
    jacobian_.assign(static_cast<std::size_t>(3 * model_.model()->nv), 0.0);
    for (int k = 0; k < ball_count(); ++k) {
        balls_[static_cast<std::size_t>(k)].state.position = kParked;
        place_ball(k);
    }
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
    r.feedback.joints = egm_joints_to_degrees(joints());
    r.feedback.has_time = true;
    r.feedback.time = clock;
    r.has_planned = true;
    r.planned.has_joints = true;
    r.planned.joints = egm_joints_to_degrees(motion_.reference());
    r.planned.has_time = true;
    r.planned.time = clock;
    r.has_motor_state = true;
    r.motor_state = stop_.stopped ? EgmMotorState::kOff : EgmMotorState::kOn;
    r.has_mci_state = true;
    r.mci_state = stop_.stopped ? EgmMciState::kError : EgmMciState::kRunning;
    r.has_mci_convergence_met = true;
    r.mci_convergence_met = false;
    r.has_rapid_exec_state = true;
    r.rapid_exec_state = stop_.stopped ? EgmRapidExecState::kStopped : EgmRapidExecState::kRunning;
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
    if (stop_.stopped) return true;  // read, but a stopped controller moves nothing
    motion_.add_reference(answered_time, position, speed);
    return true;
}

void SimCell::launch(const Throw& t, int ball) {
    BallSlot& b = balls_[static_cast<std::size_t>(ball)];
    b.state = t.launch;
    b.acceleration = ball_acceleration(b.state.velocity, drag_);
    b.in_flight = true;
    place_ball(ball);
    b.referee.reset();
    b.impact = BallImpact{};
    b.on_shield = false;
    b.plate_crossing.reset();
    if (ball != 0) return;
    contacts_ = RobotContacts{};
    torques_ = TorqueSums{};
    peak_utilization_ = 0.0;
}

void SimCell::park_ball(int ball) {
    BallSlot& b = balls_[static_cast<std::size_t>(ball)];
    b.in_flight = false;
    b.state = BallState{};
    b.state.position = kParked;
    b.acceleration.setZero();
    place_ball(ball);
}

bool SimCell::any_ball_in_flight() const {
    return std::any_of(balls_.begin(), balls_.end(), [](const BallSlot& b) { return b.in_flight; });
}

void SimCell::advance_cycle() {
    for (int i = 0; i < kStepsPerCycle; ++i) physics_step();
}

void SimCell::sync_model() {
    // The physical arm's and ball's states live in MuJoCo already.
    if (arm_ == ArmModel::kPhysical) return;
    mjData* d = model_.data();
    for (int j = 0; j < kJointCount; ++j) {
        d->qpos[model_.joint_qpos[j]] = motion_.position()[j];
        d->qvel[model_.joint_dof[j]] = motion_.velocity()[j];
        d->qacc[model_.joint_dof[j]] = motion_.acceleration()[j];
    }
    for (int k = 0; k < ball_count(); ++k) place_ball(k);
}

void SimCell::place_ball(int ball) {
    const BallState& state = slot(ball).state;
    const Eigen::Vector3d& acceleration = slot(ball).acceleration;
    const BallIds& ids = model_.balls[static_cast<std::size_t>(ball)];
    mjData* d = model_.data();
    double* q = d->qpos + ids.qpos;
    q[0] = state.position.x();
    q[1] = state.position.y();
    q[2] = state.position.z();
    q[3] = 1.0;
    q[4] = q[5] = q[6] = 0.0;
    double* v = d->qvel + ids.dof;
    double* a = d->qacc + ids.dof;
    for (int k = 0; k < 3; ++k) {
        v[k] = state.velocity[k];
        v[k + 3] = 0.0;
        a[k] = acceleration[k];
        a[k + 3] = 0.0;
    }
}

void SimCell::physics_step() {
    const double t = time();
    if (!stop_.stopped) motion_.step(t, kPhysicsStep);
    peak_utilization_ = std::max(peak_utilization_, motion_.utilization());
    std::array<Eigen::Vector3d, kMaxBalls> velocity_before;
    for (int k = 0; k < ball_count(); ++k) velocity_before[static_cast<std::size_t>(k)] = slot(k).state.velocity;
    if (arm_ == ArmModel::kPhysical) {
        step_physical_world();
    } else {
        for (BallSlot& b : balls_) {
            if (!b.in_flight) continue;
            b.state = ball_step(b.state, kPhysicsStep, drag_);
            b.acceleration = ball_acceleration(b.state.velocity, drag_);
        }
    }
    ++step_;
    if (arm_ == ArmModel::kPhysical) supervise();
    sync_model();
    mj_kinematics(model_.model(), model_.data());
    std::array<BallTouches, kMaxBalls> touches{};
    detect_contacts(touches.data());
    for (int k = 0; k < ball_count(); ++k) {
        BallSlot& b = balls_[static_cast<std::size_t>(k)];
        if (!b.in_flight) continue;
        const BallTouches& touch = touches[static_cast<std::size_t>(k)];
        (void)b.referee.step(
            BallStep{time(), b.state.position, b.state.velocity.norm(), touch.shield, touch.arm, touch.fixed});
        if (arm_ == ArmModel::kPhysical) track_rebound(b, velocity_before[static_cast<std::size_t>(k)], touch.shield);
        // Where the incoming ball meets the plate's plane: after a bounce off the pole or the
        // floor the ball flies elsewhere, and its later crossing says nothing about the aim.
        if (!b.referee.static_touched()) step_plate_crossing(b);
    }
    if (arm_ == ArmModel::kPhysical) {
        accumulate_drive_torques();
    } else {
        accumulate_torques();
    }
}

void SimCell::step_physical_world() {
    mjModel* m = model_.model();
    mjData* d = model_.data();
    // Motors off, brakes on: the arm stays where it stopped; only a flying ball still moves.
    const bool flying = any_ball_in_flight();
    if (stop_.stopped && !flying) {
        torque_.setZero();
        return;
    }
    for (int k = 0; k < ball_count(); ++k) {
        if (slot(k).in_flight) continue;
        balls_[static_cast<std::size_t>(k)].acceleration.setZero();
        place_ball(k);
    }
    const JointVector held = q_;
    mj_step1(m, d);
    const int substeps = flying && ball_near_contact() ? kBallContactSubsteps : 1;
    const double dt = kPhysicsStep / substeps;
    m->opt.timestep = dt;
    for (int k = 0; k < substeps; ++k) {
        if (k > 0) mj_step1(m, d);
        apply_drives_and_drag();
        mj_step2(m, d);
        if (flying) add_ball_contact_forces(dt);
        if (stop_.stopped) {
            for (int j = 0; j < kJointCount; ++j) {
                d->qpos[model_.joint_qpos[j]] = held[j];
                d->qvel[model_.joint_dof[j]] = 0.0;
            }
        }
    }
    m->opt.timestep = kPhysicsStep;
    for (int j = 0; j < kJointCount; ++j) {
        q_[j] = d->qpos[model_.joint_qpos[j]];
        qd_[j] = d->qvel[model_.joint_dof[j]];
    }
    for (int k = 0; k < ball_count(); ++k) {
        BallSlot& b = balls_[static_cast<std::size_t>(k)];
        if (!b.in_flight) continue;
        const BallIds& ids = model_.balls[static_cast<std::size_t>(k)];
        for (int a = 0; a < 3; ++a) {
            b.state.position[a] = d->qpos[ids.qpos + a];
            b.state.velocity[a] = d->qvel[ids.dof + a];
        }
    }
}

void SimCell::apply_drives_and_drag() {
    const mjModel* m = model_.model();
    mjData* d = model_.data();
    mju_zero(d->qfrc_applied, m->nv);
    if (stop_.stopped) {
        torque_.setZero();
    } else {
        const ServoReference reference{motion_.position(), motion_.velocity(), motion_.acceleration()};
        bool saturated[kJointCount] = {};
        torque_ = servo_.torque(m, d, model_.joint_dof, reference, saturated);
        gravity_ = gravity_torque();
        for (int j = 0; j < kJointCount; ++j) d->qfrc_applied[model_.joint_dof[j]] = torque_[j];
    }
    // The drag of ball_flight.hpp as a force at each ball's centre; MuJoCo adds gravity.
    for (int k = 0; k < ball_count(); ++k) {
        const BallIds& ids = model_.balls[static_cast<std::size_t>(k)];
        mjtNum* force = d->xfrc_applied + 6 * ids.body;
        mju_zero(force, 6);
        if (!slot(k).in_flight) continue;
        const Eigen::Vector3d v(d->qvel[ids.dof], d->qvel[ids.dof + 1], d->qvel[ids.dof + 2]);
        const Eigen::Vector3d drag = -kBallMass * drag_ * v.norm() * v;
        for (int a = 0; a < 3; ++a) force[a] = drag[a];
    }
}

bool SimCell::ball_near_contact() const {
    // The ball's pairs are in the contact list from kBallContactMargin on (sim_model.cpp).
    const mjModel* m = model_.model();
    const mjData* d = model_.data();
    for (int i = 0; i < d->ncon; ++i) {
        const mjContact& c = d->contact[i];
        const int role = role_of_geom_pair_[static_cast<std::size_t>(c.geom1 * m->ngeom + c.geom2)];
        if (role >= static_cast<int>(PairRole::kBallShield)) return true;
    }
    return false;
}

void SimCell::add_ball_contact_forces(double dt) {
    const mjModel* m = model_.model();
    mjData* d = model_.data();
    std::array<JointVector, kMaxBalls> torque;
    torque.fill(JointVector::Zero());
    std::array<bool, kMaxBalls> touched{};
    for (int i = 0; i < d->ncon; ++i) {
        const mjContact& c = d->contact[i];
        const int role = role_of_geom_pair_[static_cast<std::size_t>(c.geom1 * m->ngeom + c.geom2)];
        const bool on_shield = role == static_cast<int>(PairRole::kBallShield);
        if (c.dist >= 0.0 || (!on_shield && role != static_cast<int>(PairRole::kBallRobot))) continue;
        mjtNum local[6];
        mj_contactForce(m, d, i, local);
        // The contact frame's rows are the normal (geom1 towards geom2) and two tangents; the
        // force acts on geom2, its opposite on geom1.
        Eigen::Vector3d on_geom2 = Eigen::Vector3d::Zero();
        for (int r = 0; r < 3; ++r) {
            for (int a = 0; a < 3; ++a) on_geom2[a] += c.frame[3 * r + a] * local[r];
        }
        const int ball_is_geom1 = model_.ball_of_geom(c.geom1);
        const bool arm_is_geom2 = ball_is_geom1 >= 0;
        const auto ball = static_cast<std::size_t>(arm_is_geom2 ? ball_is_geom1 : model_.ball_of_geom(c.geom2));
        if (!balls_[ball].in_flight) continue;
        const Eigen::Vector3d on_arm = arm_is_geom2 ? on_geom2 : Eigen::Vector3d(-on_geom2);
        if (on_shield) balls_[ball].impact.shield_impulse += dt * on_arm;
        mj_jac(m, d, jacobian_.data(), nullptr, c.pos, m->geom_bodyid[arm_is_geom2 ? c.geom2 : c.geom1]);
        for (int j = 0; j < kJointCount; ++j) {
            for (int a = 0; a < 3; ++a) {
                torque[ball][j] += jacobian_[static_cast<std::size_t>(a * m->nv + model_.joint_dof[j])] * on_arm[a];
            }
        }
        touched[ball] = true;
    }
    for (std::size_t k = 0; k < balls_.size(); ++k) {
        if (touched[k]) balls_[k].impact.peak_torque = balls_[k].impact.peak_torque.cwiseMax(torque[k].cwiseAbs());
    }
}

void SimCell::track_rebound(BallSlot& b, const Eigen::Vector3d& velocity_before, bool on_shield) {
    if (on_shield && !b.on_shield && !b.impact.rebounded && b.impact.incoming.isZero()) {
        b.impact.incoming = velocity_before;
    }
    if (!on_shield && b.on_shield && !b.impact.rebounded) {
        b.impact.rebounded = true;
        b.impact.rebound = b.state.velocity;
    }
    b.on_shield = on_shield;
}

void SimCell::supervise() {
    if (stop_.stopped) return;
    const JointVector error = tracking_error();
    const JointVector& limit = cell_.config.robot.drives.tracking_limit;
    for (int j = 0; j < kJointCount; ++j) {
        if (std::abs(error[j]) <= limit[j]) continue;
        stop_ = ControllerStop{true, time(), j, error[j], limit[j]};
        qd_.setZero();
        for (int k = 0; k < kJointCount; ++k) model_.data()->qvel[model_.joint_dof[k]] = 0.0;
        return;
    }
}

JointVector SimCell::gravity_torque() const {
    // The torque that holds the arm against gravity at the state of mj_step1: sum over the arm's
    // bodies of J_com^T m (-g).
    const mjModel* m = model_.model();
    const mjData* d = model_.data();
    mjtNum* jacp = jacobian_.data();
    JointVector tau = JointVector::Zero();
    for (const int body : model_.link_body) {
        mj_jacBodyCom(m, d, jacp, nullptr, body);
        for (int j = 0; j < kJointCount; ++j) {
            const int dof = model_.joint_dof[j];
            for (int a = 0; a < 3; ++a) {
                tau[j] -= m->body_mass[body] * m->opt.gravity[a] * jacp[static_cast<std::size_t>(a * m->nv + dof)];
            }
        }
    }
    return tau;
}

void SimCell::step_plate_crossing(BallSlot& b) {
    const mjData* d = model_.data();
    const int g = model_.shield_geom;
    Eigen::Matrix3d axes;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) axes(r, c) = d->geom_xmat[9 * g + 3 * r + c];  // row-major
    const Eigen::Vector3d box_centre(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    b.plate_crossing.step(time(), b.state.position, box_centre + 0.5 * cell_.config.shield.thickness * axes.col(2),
                          axes);
}

void SimCell::detect_contacts(BallTouches* touches) {
    const mjModel* m = model_.model();
    mjData* d = model_.data();
    mj_collision(m, d);
    bool counted[4] = {};
    for (int i = 0; i < d->ncon; ++i) {
        const mjContact& c = d->contact[i];
        if (c.dist > 0.0) continue;
        const int role = role_of_geom_pair_[static_cast<std::size_t>(c.geom1 * m->ngeom + c.geom2)];
        const auto ball_touches = [&]() -> BallTouches& {
            const int ball = model_.ball_of_geom(c.geom1);
            return touches[ball >= 0 ? ball : model_.ball_of_geom(c.geom2)];
        };
        switch (static_cast<PairRole>(role)) {
            case PairRole::kBallShield: ball_touches().shield = true; break;
            case PairRole::kBallRobot: ball_touches().arm = true; break;
            case PairRole::kBallStatic: ball_touches().fixed = true; break;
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

void SimCell::accumulate_drive_torques() {
    torques_.throw_window.add(torque_, gravity_);
    if (qd_.cwiseAbs().maxCoeff() > kMovingSpeed) torques_.moving.add(torque_, gravity_);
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
