#pragma once
// Ceres logs through glog. Nothing in psdtrace initialises glog (the host process may): when
// no one has, messages below ERROR are dropped so a library call prints nothing. glog CHECKs
// abort the process, so every input is validated before it reaches Ceres.

namespace psdtrace::detail {

//! Idempotent and thread-safe; call before any Ceres solve.
void quiet_ceres_logging() noexcept;

}  // namespace psdtrace::detail
