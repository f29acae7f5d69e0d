#pragma once
//! Umbrella header: every public area of the psdtrace core.

#include "psdtrace/backlash.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/kinematics.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/sim/drive.hpp"
#include "psdtrace/types.hpp"
#include "psdtrace/version.hpp"
