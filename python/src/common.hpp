#pragma once
// Shared by the binding files of the module helitrack._helitrack: array conversions with shape and dtype checks
// (a wrong array is a ValueError naming the argument and the expected shape), JSON <-> Python, and the entry points
// of each topic.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>
#include <string>

#include "helitrack/math/types.hpp"
#include "helitrack/model/helicopter.hpp"

namespace helitrack::python {

namespace py = pybind11;

/// `obj` as a NumPy array of real numbers (bool, complex, strings and objects are refused), or a ValueError naming
/// `name`.
py::array RealArray(py::handle obj, const std::string& name);

/// The shape of an array as "(3,)" or "(4, 2)".
std::string ShapeText(const py::array& array);

/// A length-N vector from any array-like of shape (N,), or a ValueError "NAME: expected shape (N,), got (M,)".
template <int N>
Eigen::Matrix<double, N, 1> ToVec(py::handle obj, const std::string& name) {
  const py::array array = RealArray(obj, name);
  if (array.ndim() != 1 || array.shape(0) != N) {
    throw py::value_error(name + ": expected shape (" + std::to_string(N) + ",), got " + ShapeText(array));
  }
  const auto values = py::array_t<double, py::array::forcecast>::ensure(array);
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = values.at(i);
  return v;
}

/// Defines a read-write property for a fixed-size vector member: reading gives a NumPy view of the member (writing
/// into it changes the object), assigning checks the shape.
template <class PyClass, int N, class Owner>
void DefVector(PyClass& cls, const char* name, Eigen::Matrix<double, N, 1> Owner::*member, const char* doc) {
  using Class = typename PyClass::type;
  const std::string qualified = std::string(py::str(cls.attr("__name__"))) + "." + name;
  cls.def_property(
      name,
      py::cpp_function([member](Class& self) -> Eigen::Matrix<double, N, 1>& { return self.*member; },
                       py::return_value_policy::reference_internal),
      py::cpp_function([member, qualified](Class& self, py::handle value) {
        self.*member = ToVec<N>(value, qualified);
      }),
      doc);
}

/// A RotorInputs, or (T_M [N], T_T [N], a [rad], b [rad]) of shape (4,).
RotorInputs AsRotorInputs(py::handle obj, const std::string& name);

/// A JSON value as the equivalent Python object (dict, list, float, int, bool, str, None).
py::object JsonToPython(const nlohmann::json& value);

void BindModel(py::module_& m);
void BindControl(py::module_& m);
void BindEstimation(py::module_& m);
void BindSimulation(py::module_& m);

}  // namespace helitrack::python
