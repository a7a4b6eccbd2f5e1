// helitrack._helitrack: the C++ library as a Python module (docs/python.md). The topics live in their own files:
// model_bindings.cpp (parameters, plant eqs 1-13, hover trim), control_bindings.cpp (references, controllers and the
// Python-subclassable controller interface), estimation_bindings.cpp (sensor samples and the state estimators as
// step-by-step objects), simulation_bindings.cpp (scenarios, the closed loop, metrics).
#include <string>

#include "common.hpp"
#include "helitrack/io/config_reader.hpp"
#include "helitrack/io/results_io.hpp"

namespace helitrack::python {

py::array RealArray(py::handle obj, const std::string& name) {
  py::array array = py::array::ensure(obj);
  if (!array) {
    throw py::value_error(name + ": expected an array of real numbers, got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  const char kind = array.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::value_error(name + ": expected real numbers (float64), got dtype " +
                          std::string(py::str(array.dtype())));
  }
  return array;
}

std::string ShapeText(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t i = 0; i < array.ndim(); ++i) {
    text += std::to_string(array.shape(i));
    if (array.ndim() == 1 || i + 1 < array.ndim()) text += array.ndim() == 1 ? "," : ", ";
  }
  return text + ")";
}

py::object JsonToPython(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(value.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(value.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(value.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(value.get<double>());
    case nlohmann::json::value_t::string: return py::str(value.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list list;
      for (const auto& item : value) list.append(JsonToPython(item));
      return list;
    }
    case nlohmann::json::value_t::object: {
      py::dict dict;
      for (const auto& [key, item] : value.items()) dict[py::str(key)] = JsonToPython(item);
      return dict;
    }
    default: return py::none();
  }
}

}  // namespace helitrack::python

PYBIND11_MODULE(_helitrack, m) {
  namespace hp = helitrack::python;
  m.doc() =
      "helitrack: trajectory tracking for small unmanned helicopters (MPC + backstepping), the C++ library in "
      "Python. Units SI, angles in radians, NED inertial frame, body x forward / y right / z down.";
  m.attr("__version__") = HELITRACK_VERSION;
  // Bad input (an unknown key, a value of the wrong type or out of range): the one-line message of the C++ library,
  // naming the key. A ValueError, so that `except ValueError` catches it too.
  pybind11::register_exception<helitrack::io::ConfigError>(m, "ConfigError", PyExc_ValueError);
  // A result folder that may not be written (a file, a folder helitrack did not write, one being written by another
  // run): bad input too, a subclass of ConfigError.
  pybind11::register_exception<helitrack::io::OutputError>(m, "OutputError", m.attr("ConfigError").ptr());
  hp::BindModel(m);
  hp::BindControl(m);
  hp::BindEstimation(m);
  hp::BindSimulation(m);
}
