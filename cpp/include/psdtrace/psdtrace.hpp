#pragma once
//! Umbrella header: every public area of the psdtrace core.

#include "psdtrace/error.hpp"
#include "psdtrace/metrics.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/recovery.hpp"
#include "psdtrace/types.hpp"
#include "psdtrace/version.hpp"
