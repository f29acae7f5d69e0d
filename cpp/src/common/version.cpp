#include "psdtrace/version.hpp"

namespace psdtrace {
const char* version() noexcept { return PSDTRACE_VERSION_STRING; }
}  // namespace psdtrace
