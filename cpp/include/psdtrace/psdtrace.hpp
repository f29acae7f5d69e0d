#pragma once
//! Umbrella header: every public area of the psdtrace core.

#include "psdtrace/backlash.hpp"
#include "psdtrace/calibration.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"
#include "psdtrace/follower.hpp"
#include "psdtrace/fusion.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/sim/drive.hpp"
#include "psdtrace/sim/contact.hpp"
#include "psdtrace/sim/contour.hpp"
#include "psdtrace/sim/force_sensor.hpp"
#include "psdtrace/sim/psd_camera.hpp"
#include "psdtrace/metrics.hpp"
#include "psdtrace/recovery.hpp"
#include "psdtrace/types.hpp"
#include "psdtrace/version.hpp"
