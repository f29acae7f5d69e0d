// Old spellings kept for one release: one line on stderr the first time each is used.
#pragma once

#include <pybind11/pybind11.h>

#include <set>
#include <string>

namespace psdtrace::bindings {

//! "psdtrace: deprecated: <message>" on sys.stderr, once per message per process (the GIL is
//! held by every binding that calls it). The same line as psdtrace.config.deprecated.
inline void deprecated_once(const std::string& message) {
  static std::set<std::string> said;
  if (!said.insert(message).second) return;
  pybind11::module_::import("sys").attr("stderr").attr("write")("psdtrace: deprecated: " + message + "\n");
}

//! A read-write attribute `old_name` standing for `member` (its new name), saying `message` once.
template <typename Class, typename Value>
void deprecated_field(pybind11::class_<Class>& cls, const char* old_name, const char* message, Value Class::*member) {
  cls.def_property(
      old_name,
      [message, member](const Class& self) {
        deprecated_once(message);
        return self.*member;
      },
      [message, member](Class& self, const Value& value) {
        deprecated_once(message);
        self.*member = value;
      });
}

}  // namespace psdtrace::bindings
