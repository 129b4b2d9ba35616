#include "py_errors.hpp"

#include <array>
#include <string>

namespace py = pybind11;

namespace brickpy {
namespace {

struct ErrorClass {
  brickfmt::ErrorCode code;
  const char* name;   // the Python class name
  PyObject* builtin;  // a second base class, or null
  const char* doc;
};

const std::array<ErrorClass, 7>& error_classes() {
  using brickfmt::ErrorCode;
  static const std::array<ErrorClass, 7> classes{{
      {ErrorCode::kInvalidArgument, "InvalidArgumentError", PyExc_ValueError,
       "An option or parameter is out of range."},
      {ErrorCode::kIo, "IoError", PyExc_OSError, "The operating system refused a read, write, open or rename."},
      {ErrorCode::kCorrupt, "CorruptError", nullptr,
       "A file's bytes contradict the spec; the message names the level, brick and byte offset."},
      {ErrorCode::kUnsupported, "UnsupportedError", nullptr,
       "Valid but not handled here (a newer major version, a dtype the format lacks)."},
      {ErrorCode::kOutOfMemory, "OutOfMemoryError", PyExc_MemoryError,
       "The memory budget cannot hold what is needed; the message says how much."},
      {ErrorCode::kCancelled, "CancelledError", nullptr, "A progress callback asked to stop."},
      {ErrorCode::kInternal, "InternalError", nullptr, "A bug in brickfmt: an invariant did not hold."},
  }};
  return classes;
}

// By error code; filled once at import. The classes live as long as the core module.
std::array<PyObject*, 8> g_classes{};

// Each extension module translates its own StatusError (the type is hidden in each).
void register_translator() {
  py::register_exception_translator([](std::exception_ptr p) {
    if (!p) return;
    try {
      std::rethrow_exception(p);
    } catch (const StatusError& e) {
      const auto i = static_cast<std::size_t>(e.status().code());
      PyObject* cls = i < g_classes.size() && g_classes[i]
                          ? g_classes[i]
                          : g_classes[static_cast<std::size_t>(brickfmt::ErrorCode::kInternal)];
      PyErr_SetString(cls, e.status().message().c_str());
    }
  });
}

}  // namespace

void register_errors(py::module_& m) {
  PyObject* base = PyErr_NewExceptionWithDoc(
      "brickfmt.Error", "Every error brickfmt raises; `code` is the library's error code.", PyExc_Exception, nullptr);
  if (!base) throw py::error_already_set();
  m.attr("Error") = py::handle(base);
  py::handle(base).attr("code") = py::none();
  for (const ErrorClass& c : error_classes()) {
    py::object bases =
        c.builtin ? py::make_tuple(py::handle(base), py::handle(c.builtin)) : py::make_tuple(py::handle(base));
    const std::string qualified = std::string("brickfmt.") + c.name;
    PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), c.doc, bases.ptr(), nullptr);
    if (!cls) throw py::error_already_set();
    py::handle(cls).attr("code") = static_cast<int>(c.code);
    m.attr(c.name) = py::handle(cls);
    g_classes[static_cast<std::size_t>(c.code)] = cls;
  }
  register_translator();
}

void use_errors_of(const py::module_& core) {
  for (const ErrorClass& c : error_classes()) {
    g_classes[static_cast<std::size_t>(c.code)] = core.attr(c.name).ptr();  // a reference the core module holds
  }
  register_translator();
}

}  // namespace brickpy
