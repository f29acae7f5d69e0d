#pragma once

namespace psdtrace {
//! Version of the C++ core; the Python package reports the same string.
const char* version() noexcept;
}  // namespace psdtrace
