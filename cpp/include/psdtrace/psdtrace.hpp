#pragma once
//! Umbrella header: every public area of the psdtrace core.

#include "psdtrace/error.hpp"
#include "psdtrace/follower.hpp"
#include "psdtrace/psd.hpp"
#include "psdtrace/types.hpp"
#include "psdtrace/version.hpp"
