#include "sim/sim_runner.hpp"

#include <time.h>

#include <cmath>
#include <stdexcept>

namespace parry::sim {
namespace {

double monotonic() {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void sleep_until(double t) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(std::floor(t));
    ts.tv_nsec = static_cast<long>((t - std::floor(t)) * 1e9);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    }
}

}  // namespace

SimRunner::SimRunner(const CellSetup& cell, SimCell& world, EgmPeer& peer, const RunConfig& config, Hooks hooks)
    : cell_(cell), world_(world), peer_(peer), config_(config), hooks_(std::move(hooks)) {}

bool SimRunner::at_rest_home() const {
    return (world_.joints() - cell_.config.robot.home).cwiseAbs().maxCoeff() < config_.home_tolerance &&
           world_.joint_speeds().cwiseAbs().maxCoeff() < config_.rest_speed;
}

bool SimRunner::cycle() {
    const double t = world_.time();
    if (clock_ != nullptr) clock_->publish(t, true, static_cast<std::uint64_t>(world_.cycle()));
    EgmSensor reply;
    if (!config_.lockstep) {
        const double deadline = wall_start_ + t;
        sleep_until(deadline);
        const double late = monotonic() - deadline;
        stats_.max_late = std::max(stats_.max_late, late);
        if (late > 0.5 * kEgmCycle) {
            // A real controller never sends a burst to catch up, so neither does this one: the
            // schedule slips by the lateness and the next cycles keep their 4 ms spacing (a
            // burst of EgmRobots makes parryd see sub-millisecond cycles).
            ++stats_.late_cycles;
            wall_start_ += late;
            stats_.slipped += late;
        }
        // Replies that came in during the last cycle answer the previous EgmRobot.
        if (peer_.receive_newest(reply, 0.0) && have_previous_) {
            if (world_.apply_sensor(reply, previous_time_)) {
                ++stats_.replies;
            } else {
                ++stats_.rejected;
            }
        } else if (have_previous_) {
            ++stats_.missing;
        }
    }
    if (!peer_.send(world_.robot_message())) return false;
    ++stats_.sent;
    have_previous_ = true;
    previous_time_ = t;
    if (config_.lockstep) {
        if (peer_.receive_newest(reply, config_.reply_timeout)) {
            if (world_.apply_sensor(reply, t)) {
                ++stats_.replies;
            } else {
                ++stats_.rejected;
            }
        } else {
            ++stats_.missing;
        }
    }
    world_.advance_cycle();
    ++stats_.cycles;
    if (world_.stop().stopped && stopped_at_ < 0.0) {
        stopped_at_ = world_.time();
        stats_.stop = world_.stop();
    }
    if (hooks_.after_cycle) hooks_.after_cycle(world_);
    if (at_rest_home()) {
        if (rest_since_ < 0.0) rest_since_ = world_.time();
    } else {
        rest_since_ = -1.0;
    }
    return true;
}

bool SimRunner::run_until(const std::function<bool()>& done, double max_time) {
    const double end = world_.time() + max_time;
    while (!done() && world_.time() < end - 1e-9) {
        if (!cycle()) return false;
        if (stopped_at_ >= 0.0 && world_.time() - stopped_at_ >= config_.stop_report - 1e-9) return false;
    }
    return true;
}

void SimRunner::follow(Flight& f) {
    ThrowRecord& record = f.record;
    const double since = world_.time() - record.launched_at;
    if (!f.told && since >= record.prediction.due_at - 1e-9) {
        f.told = true;
        if (hooks_.perception) hooks_.perception(record.prediction.line);
        if (config_.lockstep && config_.lockstep_handover > 0.0) sleep_until(monotonic() + config_.lockstep_handover);
    }
    record.moved_max = std::max(record.moved_max, (world_.joints() - cell_.config.robot.home).cwiseAbs().maxCoeff());
    record.tracking_error_max = std::max(record.tracking_error_max, world_.tracking_error().cwiseAbs().maxCoeff());
    const Adjudicator& referee = world_.adjudicator(f.slot);
    auto snapshot = [&] {
        record.decided_joints = world_.joints();
        record.decided_tracking_error = world_.tracking_error().cwiseAbs().maxCoeff();
        record.decided_ball = world_.ball(f.slot).position;
    };
    if (referee.shield_touched() && record.shield_touch_after < 0.0) {
        record.shield_touch_after = referee.shield_touched_at() - record.launched_at;
        snapshot();
    }
    if (f.decided < 0.0 && referee.outcome() != Outcome::kPending) {
        f.decided = world_.time();
        record.outcome = referee.outcome();
        if (!referee.shield_touched()) snapshot();
        record.decided_after = referee.decided_at() - record.launched_at;
        record.ball_touched_arm = referee.arm_touched();
        record.ball_touched_shield = referee.shield_touched();
        record.ball_touched_static = referee.static_touched();
        record.impact = world_.impact(f.slot);
        record.plate_crossing = world_.plate_crossing(f.slot);
        world_.park_ball(f.slot);
    }
    // A ball that misses D_i and the arm ends with its flight (+0.5 s).
    const bool touched = referee.shield_touched() || referee.arm_touched();
    if (f.decided < 0.0 && !touched && since > record.shot.flight_time + 0.5) {
        f.decided = world_.time();
        record.decided_after = since;
        record.ball_touched_static = referee.static_touched();
        record.plate_crossing = world_.plate_crossing(f.slot);
        world_.park_ball(f.slot);
    }
}

ThrowPlan plan_throws(const CellConfig& cell, const RunConfig& config) {
    Launcher launcher(cell, config.distribution, config.seed, config.launch_filter);
    VolleyGaps gaps(config.volley, config.seed);
    const int per_volley = config.volley.size;
    ThrowPlan plan;
    plan.records.resize(static_cast<std::size_t>(config.throws * per_volley));
    plan.offsets.assign(plan.records.size(), 0.0);
    for (int v = 0; v < config.throws; ++v) {
        const std::vector<double> volley_offsets = gaps.next_offsets();
        for (int k = 0; k < per_volley; ++k) {
            const auto n = static_cast<std::size_t>(v * per_volley + k);
            ThrowRecord& r = plan.records[n];
            try {
                r.shot = launcher.next();
            } catch (const std::runtime_error& e) {
                if (!config.volley.requested) throw;
                throw std::runtime_error("ball " + std::to_string(k + 1) + " of volley " + std::to_string(v + 1) +
                                         " cannot be drawn: " + e.what());
            }
            r.volley = v;
            r.ball_index = k;
            r.ball_id = static_cast<int>(n) + 1;
            plan.offsets[n] = volley_offsets[static_cast<std::size_t>(k)];
            const int steps = static_cast<int>(std::lround(r.shot.flight_time / kFlightStep));
            r.prediction = oracle_prediction(r.shot, ball_flight(r.shot.launch, kFlightStep, steps, launcher.drag()),
                                             cell, config.oracle, r.ball_id);
        }
    }
    plan.filtered = launcher.filtered();
    return plan;
}

bool SimRunner::run() { return run(plan_throws(cell_.config, config_)); }

bool SimRunner::run(const ThrowPlan& plan) {
    const int per_volley = config_.volley.size;
    const std::vector<ThrowRecord>& planned = plan.records;
    const std::vector<double>& offsets = plan.offsets;
    stats_.filtered = plan.filtered;
    wall_start_ = monotonic() + 0.01;
    const double wall_begin = monotonic();
    bool ok = run_until([] { return false; }, config_.warmup);
    auto rested = [&] { return rest_since_ >= 0.0 && world_.time() - rest_since_ >= config_.settle_time - 1e-9; };
    for (int v = 0; ok && v < config_.throws; ++v) {
        ok = run_until(rested, config_.throw_timeout);
        if (!ok) break;
        const double volley_start = world_.time();
        const auto first = static_cast<std::size_t>(v * per_volley);
        std::vector<Flight> flights;
        auto launch_due = [&] {
            while (flights.size() < static_cast<std::size_t>(per_volley) &&
                   world_.time() >= volley_start + offsets[first + flights.size()] - 1e-9) {
                Flight f{planned[first + flights.size()], static_cast<int>(flights.size())};
                const double launched = world_.time();
                f.record.launched_at = launched;
                // Real time: the wall instant the world is at `launched` (the next cycle's deadline).
                f.record.launched_wall = config_.lockstep ? monotonic() : wall_start_ + launched;
                if (!flights.empty()) f.record.interval = launched - flights.back().record.launched_at;
                world_.launch(f.record.shot, f.slot);
                flights.push_back(f);
            }
        };
        // The volley ends when every ball is launched, told and decided, after_decision has passed
        // since the last decision, and the arm rests at home.
        auto finished = [&] {
            launch_due();
            double last_decided = -1.0;
            bool all = flights.size() == static_cast<std::size_t>(per_volley);
            for (Flight& f : flights) {
                follow(f);
                all = all && f.told && f.decided >= 0.0;
                last_decided = std::max(last_decided, f.decided);
            }
            return all && world_.time() - last_decided >= config_.after_decision - 1e-9 && rested();
        };
        ok = run_until(finished, config_.throw_timeout + offsets[first + static_cast<std::size_t>(per_volley) - 1]);
        for (Flight& f : flights) {
            ThrowRecord& record = f.record;
            record.settled = rested();
            record.home_error = (world_.joints() - cell_.config.robot.home).cwiseAbs().maxCoeff();
            record.contacts = world_.contacts();
            record.torques = world_.torques();
            record.peak_utilization = world_.peak_utilization();
            records_.push_back(record);
            if (hooks_.throw_done) hooks_.throw_done(record);
        }
    }
    if (clock_ != nullptr) clock_->publish(world_.time(), false, static_cast<std::uint64_t>(world_.cycle()));
    stats_.sim_time = world_.time();
    stats_.wall_time = monotonic() - wall_begin;
    return ok;
}

}  // namespace parry::sim
