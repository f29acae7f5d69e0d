#pragma once
//! Umbrella header: every public area of the psdtrace core.

#include "psdtrace/calibration.hpp"
#include "psdtrace/error.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/types.hpp"
#include "psdtrace/version.hpp"
