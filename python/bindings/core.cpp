// sedem._core: the engine from Python (pybind11). A Scenario from TOML text (the Python side turns a dict into it),
// a System built from it exactly as `sedem run` builds one, stepped from Python, with its particle arrays as numpy
// arrays that view the engine's memory (no copies; valid while the System lives, refreshed in place by each step).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "core/error.hpp"
#include "integrate/system.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace py = pybind11;

namespace {

// A validated scenario and the warnings its loading gave.
struct PyScenario {
  sedem::Scenario scenario;
  std::vector<std::string> warnings;
};

// sedem's input errors as Python's ValueError, one message per line.
[[noreturn]] void raise_value_error(const sedem::InputError& e) {
  std::string what;
  for (const auto& m : e.messages()) what += (what.empty() ? "" : "\n") + m;
  throw py::value_error(what);
}

PyScenario load(const std::string& text, const std::string& source) {
  try {
    auto r = sedem::load_scenario_string(text, source);
    return {std::move(r.scenario), std::move(r.warnings)};
  } catch (const sedem::InputError& e) {
    raise_value_error(e);
  }
}

// A read-only numpy view of one of the System's particle arrays, kept alive by the Python System object.
template <class T>
py::array_t<T> view(const std::vector<T>& v, py::handle owner) {
  py::array_t<T> a({static_cast<py::ssize_t>(v.size())}, {static_cast<py::ssize_t>(sizeof(T))}, v.data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "sedem's engine: build a System from a scenario and step it (see the sedem package)";

  py::class_<PyScenario>(m, "Scenario")
      .def_static("from_toml", &load, py::arg("text"), py::arg("source") = "<python>",
                  "a validated scenario from TOML text; ValueError with sedem's messages (source:line) otherwise")
      .def_property_readonly("warnings", [](const PyScenario& s) { return s.warnings; })
      .def_property_readonly("duration", [](const PyScenario& s) { return s.scenario.duration; })
      .def("resolved_toml", [](const PyScenario& s) { return sedem::to_resolved_toml(s.scenario); },
           "the scenario with every default filled in, as TOML");

  py::class_<sedem::System>(m, "System")
      .def(py::init([](const PyScenario& s) {
             try {
               sedem::System system = sedem::build_system(s.scenario, sedem::build_particles(s.scenario));
               system.set_spatial_order(false);  // `arrays` are views by slot = id, read between any two steps
               return system;
             } catch (const sedem::InputError& e) {
               raise_value_error(e);
             }
           }),
           py::arg("scenario"), "the particles placed and the engine built as `sedem run` does (same seed, same bits)")
      .def(
          "step", [](sedem::System& s, std::int64_t n) { for (std::int64_t k = 0; k < n; ++k) s.step(); },
          py::arg("n") = 1, py::call_guard<py::gil_scoped_release>(), "n velocity-Verlet steps")
      .def(
          "run_until",
          [](sedem::System& s, double t) {
            while (s.time() + s.dt() < t) s.step();
            if (s.time() < t) s.step_to(t);
          },
          py::arg("t"), py::call_guard<py::gil_scoped_release>(),
          "steps to time t [s] exactly (the last step shortened, as a run ends at its duration)")
      .def_property_readonly("time", &sedem::System::time, "simulated time [s]")
      .def_property_readonly("dt", &sedem::System::dt, "the next step [s]")
      .def_property_readonly("steps", &sedem::System::steps)
      .def_property_readonly("kinetic_energy", &sedem::System::kinetic_energy, "[J]")
      .def_property_readonly("max_speed", &sedem::System::max_speed, "[m/s]")
      .def_property_readonly("size", [](const sedem::System& s) { return s.particles().size(); })
      .def(
          "contacts",
          [](const sedem::System& s) {
            const sedem::ContactSummary c = s.contact_summary();
            py::dict d;
            d["per_particle"] = c.contacts;
            d["pair_contacts"] = c.pair_contacts;
            d["wall_contacts"] = c.wall_contacts;
            d["floor_force"] = c.floor_force;
            d["max_overlap_ratio"] = c.max_overlap_ratio;
            d["pairs"] = c.pairs;
            return d;
          },
          "contacts now: per particle (walls included), pair and wall counts, the floor's normal force [N], max "
          "delta/r, the touching pairs (i < j)")
      .def_property_readonly(
          "arrays",
          [](py::object self) {
            const sedem::Particles& p = self.cast<const sedem::System&>().particles();
            py::dict d;
            d["x"] = view(p.x, self);
            d["y"] = view(p.y, self);
            d["z"] = view(p.z, self);
            d["vx"] = view(p.vx, self);
            d["vy"] = view(p.vy, self);
            d["vz"] = view(p.vz, self);
            d["fx"] = view(p.fx, self);
            d["fy"] = view(p.fy, self);
            d["fz"] = view(p.fz, self);
            d["radius"] = view(p.radius, self);
            d["mass"] = view(p.mass, self);
            d["id"] = view(p.id, self);
            d["species"] = view(p.species, self);
            return d;
          },
          "read-only numpy views of the particle arrays (SI: m, m/s, N, kg), by slot; no copies, updated in place "
          "by each step");
}
