#include "common/detail/quiet_logging.hpp"

#include <glog/logging.h>

namespace psdtrace::detail {

void quiet_ceres_logging() noexcept {
  // A function-local static is initialised exactly once, thread-safely.
  static const bool quieted = [] {
    if (google::IsGoogleLoggingInitialized()) return false;
    if (FLAGS_minloglevel < google::GLOG_ERROR) FLAGS_minloglevel = google::GLOG_ERROR;
    return true;
  }();
  static_cast<void>(quieted);
}

}  // namespace psdtrace::detail
