#pragma once
// Private: validation of FollowerOptions (throws InvalidArgument naming the field).
#include "psdtrace/follower.hpp"

namespace psdtrace::detail {
void validate(const FollowerOptions& options);
}  // namespace psdtrace::detail
