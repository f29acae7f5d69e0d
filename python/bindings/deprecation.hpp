// Old spellings kept for one release: one line on stderr the first time each is used.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

namespace psdtrace::bindings {

//! "psdtrace: deprecated: <message>" on stderr, once per message per process: the Python
//! package's own `psdtrace.errors.deprecated(message, once=True)` (one place prints it).
inline void deprecated_once(const std::string& message) {
  pybind11::module_::import("psdtrace.errors").attr("deprecated")(message, pybind11::arg("once") = true);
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
