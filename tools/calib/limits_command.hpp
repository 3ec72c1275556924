#pragma once
// parry-calib limits: identifies the joint acceleration and jerk limits (limits_session.hpp)
// and writes DIR/limits.toml, DIR/report.md and the plots. See usage() in limits_command.cpp.
namespace parry::calib {

int limits_command(int argc, char** argv);

}  // namespace parry::calib
