#include "calib/drive_capability.hpp"

#include <algorithm>
#include <cmath>

#include "calib/limits_identify.hpp"
#include "sim/joint_servo.hpp"
#include "sim/sim_cell.hpp"

namespace parry::calib {
namespace {
constexpr int kBisections = 16;  // 20 v_max / 2^16: about 1e-3 rad/s^2

struct Followed {
    double error = 0.0;            // rad, largest |EGM layer's motion - joint|
    bool short_of_torque = false;  // the cycle's mean demand passed the drive's torque
    double binding_speed = 0.0;    // rad/s, where it first did
    bool planned = true;
};

class ReducedJoint {
public:
    ReducedJoint(const CellSetup& cell, sim::SimModel& model, const sim::EgmMotionConfig& egm, const JointVector& pose,
                 int joint)
        : cell_(cell),
          model_(model),
          egm_(egm),
          pose_(pose),
          joint_(joint),
          servo_(cell.config.robot.drives, cell.limits().velocity, model.model()->nv) {}

    // The excursion at level `a`.
    [[nodiscard]] Followed follow(double amplitude, double a) {
        mjModel* m = model_.model();
        mjData* d = model_.data();
        const DriveConfig& drives = cell_.config.robot.drives;
        const int dof = model_.joint_dof[joint_];
        sim::EgmMotionConfig law = egm_;
        law.lag = 0.0;  // a lag only shifts the motion in time
        sim::EgmMotion motion(law, pose_);
        double q = pose_[joint_], v = 0.0;
        Followed out;
        ExcursionLegs legs;
        if (!plan_excursion(pose_[joint_], amplitude, cell_.limits().velocity[joint_], a, legs)) {
            out.planned = false;
            return out;
        }
        for (double t = 0.0; t < legs.duration() + kRestBetween; t += sim::kEgmCycle) {
            JointVector reference = pose_, speed = JointVector::Zero();
            double ignored = 0.0;
            legs.sample(t, reference[joint_], speed[joint_], ignored);
            motion.add_reference(t, reference, speed);
            const double q_before = motion.position()[joint_];
            const double v_before = motion.velocity()[joint_];
            for (int k = 0; k < sim::kStepsPerCycle; ++k) {
                motion.step(t + k * sim::kPhysicsStep, sim::kPhysicsStep);
                // The servo's torque for the joint's state, then the joint's own dynamics.
                set_state(q, v, 0.0);
                mj_fwdPosition(m, d);
                mj_fwdVelocity(m, d);
                const sim::ServoReference ref{motion.position(), motion.velocity(), motion.acceleration()};
                bool saturated[kJointCount] = {};
                const double tau = servo_.torque(m, d, model_.joint_dof, ref, saturated)[joint_];
                const double inertia = d->qM[m->dof_Madr[dof]];
                const double acceleration =
                    (tau - d->qfrc_bias[dof] - drives.viscous[joint_] * v - drives.coulomb[joint_] * sign(v)) / inertia;
                v += acceleration * sim::kPhysicsStep;
                q += v * sim::kPhysicsStep;
                out.error = std::max(out.error, std::abs(motion.position()[joint_] - q));
            }
            // The demand of the motion itself, over the cycle: within a cycle the held speedRef
            // makes the EGM layer's acceleration ripple (about +-20 % at 1 ms), too briefly to
            // count as a shortfall.
            const double speed_mean = 0.5 * (v_before + motion.velocity()[joint_]);
            const double a_mean = (motion.velocity()[joint_] - v_before) / sim::kEgmCycle;
            set_state(0.5 * (q_before + motion.position()[joint_]), speed_mean, a_mean);
            mj_inverse(m, d);
            const double demand =
                d->qfrc_inverse[dof] + drives.viscous[joint_] * speed_mean + drives.coulomb[joint_] * sign(speed_mean);
            if (!out.short_of_torque && std::abs(demand) > servo_.available(joint_, speed_mean)) {
                out.short_of_torque = true;
                out.binding_speed = std::abs(speed_mean);
            }
        }
        return out;
    }

private:
    static double sign(double x) { return (x > 0.0) - (x < 0.0); }
    // The arm at the pose but the joint, at q, v, a.
    void set_state(double q, double v, double a) {
        mjModel* m = model_.model();
        mjData* d = model_.data();
        for (int i = 0; i < kJointCount; ++i) d->qpos[model_.joint_qpos[i]] = pose_[i];
        d->qpos[model_.joint_qpos[joint_]] = q;
        mju_zero(d->qvel, m->nv);
        mju_zero(d->qacc, m->nv);
        d->qvel[model_.joint_dof[joint_]] = v;
        d->qacc[model_.joint_dof[joint_]] = a;
    }

    const CellSetup& cell_;
    sim::SimModel& model_;
    sim::EgmMotionConfig egm_;
    JointVector pose_;
    int joint_;
    sim::JointServo servo_;
};
}  // namespace

DriveCapability drive_capability(const CellSetup& cell, sim::SimModel& model, const sim::EgmMotionConfig& egm,
                                 const JointVector& pose, int joint, double amplitude) {
    mjModel* m = model.model();
    const int saved_flags = m->opt.disableflags;
    m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT;
    JointVector saved_armature;
    for (int j = 0; j < kJointCount; ++j) {
        saved_armature[j] = m->dof_armature[model.joint_dof[j]];
        m->dof_armature[model.joint_dof[j]] = cell.config.robot.drives.armature[j];
    }
    ReducedJoint reduced(cell, model, egm, pose, joint);
    const double tolerance = joint_tolerance(cell, pose, joint);
    const double top = excursion_reach(std::abs(amplitude), cell.limits().velocity[joint]);
    DriveCapability out;
    double low = 0.0, high = top, exact_low = 0.0, exact_high = top;
    for (int i = 0; i < kBisections; ++i) {
        const double mid = 0.5 * (low + high);
        const Followed f = reduced.follow(amplitude, mid);
        (f.planned && f.error <= tolerance ? low : high) = mid;
        const double exact_mid = 0.5 * (exact_low + exact_high);
        const Followed e = reduced.follow(amplitude, exact_mid);
        if (e.planned && !e.short_of_torque) {
            exact_low = exact_mid;
        } else {
            exact_high = exact_mid;
            out.speed = e.binding_speed;
        }
    }
    out.acceleration = low;
    out.exact = exact_low;
    out.bounded = high < top;
    out.exact_bounded = exact_high < top;
    for (int j = 0; j < kJointCount; ++j) m->dof_armature[model.joint_dof[j]] = saved_armature[j];
    m->opt.disableflags = saved_flags;
    return out;
}

}  // namespace parry::calib
