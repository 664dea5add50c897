// helicontrol._core, the compiled half of the Python package (docs/python.md): the tool layer of
// src/tool/ bound with pybind11. Scenarios, controller sections and plans are read by the
// scenario reader's own rules; flights, batches, the protocol's runs and the suite are flown by
// flights.cpp with the interpreter's lock released. Every refusal is a Python exception carrying
// the C++ message: ValueError for a value the rules refuse, TypeError for a value of the wrong
// kind, FileNotFoundError for a file that is not there.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <limits>
#include <mutex>
#include <thread>

#include "flights.hpp"
#include "helicontrol/plan/shapes.hpp"
#include "registration.hpp"
#include "tool/suite_sets.hpp"

namespace py = pybind11;
using namespace helicontrol;
using namespace helicontrol::tool;

namespace {

// ---- JSON <-> Python -----------------------------------------------------------------------------

/// `path` as the messages spell it ("(root)" for the whole value).
std::string where(const std::string& path) { return path.empty() ? "(root)" : path; }

std::string type_name(py::handle h) { return py::str(py::type::handle_of(h).attr("__name__")).cast<std::string>(); }

/// A Python value as JSON: dict (string keys), list, tuple, str, bool, int, finite float, None and
/// numpy scalars and arrays; anything else is a TypeError naming the key path.
nlohmann::json to_json(py::handle h, const std::string& path) {
  if (h.is_none()) return nullptr;
  if (PyBool_Check(h.ptr())) return h.cast<bool>();
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (PyFloat_Check(h.ptr())) {
    const double v = h.cast<double>();
    if (!std::isfinite(v))
      throw py::value_error(where(path) + " = " + py::str(h).cast<std::string>() + ": must be a finite number (JSON has no " +
                            py::str(h).cast<std::string>() + ")");
    return v;
  }
  if (PyLong_Check(h.ptr()) || (PyIndex_Check(h.ptr()) && !py::isinstance<py::array>(h))) {
    const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(h.ptr()));
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
    if (overflow == 0) return static_cast<std::int64_t>(v);
    if (overflow > 0) {
      const unsigned long long u = PyLong_AsUnsignedLongLong(i.ptr());
      if (!PyErr_Occurred()) return static_cast<std::uint64_t>(u);
      PyErr_Clear();
    }
    throw py::value_error(where(path) + " = " + py::str(h).cast<std::string>() + ": must fit in 64 bits");
  }
  if (py::isinstance<py::array>(h) || py::hasattr(h, "dtype")) {  // numpy arrays and scalars: as lists / numbers
    py::object v = h.attr("tolist")();
    if (py::isinstance<py::array>(v)) throw py::type_error(where(path) + ": a numpy value that is not a number array");
    return to_json(v, path);
  }
  if (py::isinstance<py::dict>(h)) {
    nlohmann::json o = nlohmann::json::object();
    for (auto item : py::reinterpret_borrow<py::dict>(h)) {
      if (!py::isinstance<py::str>(item.first))
        throw py::type_error(where(path) + ": key " + py::repr(item.first).cast<std::string>() + " is a " +
                             type_name(item.first) + ", not a string");
      const std::string key = item.first.cast<std::string>();
      o[key] = to_json(item.second, path.empty() ? key : path + "." + key);
    }
    return o;
  }
  if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
    nlohmann::json a = nlohmann::json::array();
    std::size_t i = 0;
    for (py::handle e : h) a.push_back(to_json(e, path + "[" + std::to_string(i++) + "]"));
    return a;
  }
  throw py::type_error(where(path) + ": a " + type_name(h) +
                       " is not a value of the file format (dict, list, str, number, bool or None)");
}

py::object to_py(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const nlohmann::json& e : j) l.append(to_py(e));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = to_py(it.value());
      return d;
    }
    default: return py::none();
  }
}

/// A dict argument: TypeError for anything else.
nlohmann::json dict_json(py::handle h, const char* what) {
  if (!py::isinstance<py::dict>(h)) throw py::type_error(std::string(what) + ": expected a dict, got a " + type_name(h));
  return to_json(h, "");
}

/// Raised as FileNotFoundError.
struct MissingFile : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string trimmed(std::string s) {
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

// ---- scenarios -----------------------------------------------------------------------------------

struct PyScenario {
  ScenarioFile file;
  std::string folder;  ///< where a relative reference.track.csv is read from
};

/// Reads a scenario from JSON by the file reader's rules; ValueError with every error.
PyScenario scenario_from(const nlohmann::json& j, const std::string& folder, const std::string& label) {
  JsonErrors errors;
  PyScenario s;
  s.file = scenario_from_json(j, &errors, folder);
  s.folder = folder;
  if (!errors.empty()) throw py::value_error("scenario " + label + " refused:\n" + trimmed(errors.text()));
  return s;
}

PyScenario load_scenario(const std::string& path) {
  nlohmann::json j;
  JsonFileError e;
  if (!load_json_file(path, &j, &e)) {
    std::error_code ec;
    if (e.unreadable && !std::filesystem::exists(path, ec)) throw MissingFile(e.message(path));
    throw py::value_error(e.message(path));
  }
  // The folder absolute, so that a copy of the scenario (a pickle on a worker) reads its track
  // from the same place whatever its working directory.
  std::error_code ec;
  const std::filesystem::path folder = std::filesystem::absolute(std::filesystem::path(path), ec).parent_path();
  return scenario_from(j, ec ? std::filesystem::path(path).parent_path().string() : folder.string(), path);
}

PyScenario builtin(const std::string& name) {
  if (name != "paper-benchmark" && name != "tuning")
    throw py::value_error("name = \"" + name + "\": a built-in scenario is \"paper-benchmark\" or \"tuning\"");
  PyScenario s;
  s.file = builtin_scenario(name);
  return s;
}

PyScenario changed(const PyScenario& s, py::handle changes) {
  nlohmann::json patch = dict_json(changes, "changes");
  if (patch.contains("base"))
    throw py::value_error("base: not a change (a change keeps the scenario's other keys; start from Scenario.builtin)");
  nlohmann::json j = scenario_to_json(s.file);
  j.merge_patch(patch);
  return scenario_from(j, s.folder, "\"" + s.file.name + "\" changed");
}

// ---- controllers ---------------------------------------------------------------------------------

struct PySpec {
  nlohmann::json section;  ///< the controller section it was read from
  ControllerSpec spec;
};

PySpec spec_from_section(const nlohmann::json& section) {
  PySpec p;
  p.section = section;
  JsonErrors errors;
  if (!section.is_object()) throw py::type_error("controller: expected a dict");
  if (!controller_spec_from_json(section, "controller", &p.spec, &errors))
    throw py::value_error("controller refused:\n" + trimmed(errors.text()));
  return p;
}

PySpec scenario_controller(const PyScenario& s, const std::string& name, const std::string& preset, py::handle gains,
                           int latency) {
  ControllerOverrides o{name, preset, std::nullopt, latency};
  if (!gains.is_none()) o.gains = dict_json(gains, "gains");
  PySpec p;
  std::string error;
  if (!resolve_run_controller(s.file.controller, "\"" + s.file.name + "\"", o, &p.spec, &error, &p.section))
    throw py::value_error(trimmed(error));
  return p;
}

py::dict limits_dict(const ControllerParameters& p) {
  const InputLimits l = input_limits(p);
  py::dict d;
  d["T_min"] = l.T_min;
  d["M_t"] = l.M_t;
  d["M_r"] = py::make_tuple(l.M_r(0), l.M_r(1), l.M_r(2));
  d["roll_max"] = l.roll_max;
  d["pitch_max"] = l.pitch_max;
  return d;
}

py::list controller_table() {
  py::list out;
  for (ControllerId c : all_controllers()) {
    py::dict e;
    e["name"] = c->name;
    py::list presets;
    for (const Preset& p : c->presets) {
      py::dict d;
      d["name"] = p.name;
      d["table1"] = p.table1;
      d["origin"] = p.origin;
      d["flies"] = p.flies;
      presets.append(d);
    }
    e["presets"] = presets;
    py::dict knobs;
    for (const Knob& k : c->knobs) {
      py::dict d;
      d["lo"] = k.lo;
      d["hi"] = k.hi;
      d["unit"] = k.unit;
      d["sets"] = k.sets;
      d["note"] = k.note;
      d["refinement"] = k.refinement;
      knobs[py::str(k.key)] = d;
    }
    e["knobs"] = knobs;
    e["latency_compensation"] = static_cast<bool>(c->set_latency_ticks);
    e["max_latency_ticks"] = kMaxLatencyTicks;
    e["first_protocol"] = c->first_protocol;
    out.append(e);
  }
  return out;
}

// ---- numpy vectors -------------------------------------------------------------------------------

template <int N> Eigen::Matrix<double, N, 1> read_vector(py::handle h, const char* what) {
  using A = py::array_t<double, py::array::c_style | py::array::forcecast>;
  if (py::isinstance<py::str>(h) || py::isinstance<py::bytes>(h) || py::isinstance<py::dict>(h) || h.is_none())
    throw py::type_error(std::string(what) + ": expected " + std::to_string(N) + " numbers, got a " + type_name(h));
  A a;
  try {
    a = A::ensure(h);
  } catch (const py::error_already_set&) {
  }
  if (!a) throw py::type_error(std::string(what) + ": expected " + std::to_string(N) + " numbers, got a " + type_name(h));
  if (a.ndim() != 1 || a.size() != N)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(N) + " numbers, got " +
                          std::to_string(a.size()) + " in " + std::to_string(a.ndim()) + " dimension(s)");
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = a.at(i);
  return v;
}

Measurement<double> measurement(py::handle h) {
  const Eigen::Matrix<double, 12, 1> v = read_vector<12>(h, "y (position, velocity, euler, body_rate)");
  Measurement<double> m;
  m.position = v.segment<3>(0);
  m.velocity = v.segment<3>(3);
  m.euler = v.segment<3>(6);
  m.body_rate = v.segment<3>(9);
  return m;
}

Reference<double> reference(py::handle h) {
  const Eigen::Matrix<double, 18, 1> v =
      read_vector<18>(h, "r (position, velocity, acceleration, jerk, snap, yaw, yaw_rate, yaw_acceleration)");
  Reference<double> r;
  r.position = v.segment<3>(0);
  r.velocity = v.segment<3>(3);
  r.acceleration = v.segment<3>(6);
  r.jerk = v.segment<3>(9);
  r.snap = v.segment<3>(12);
  r.yaw = v(15);
  r.yaw_rate = v(16);
  r.yaw_acceleration = v(17);
  return r;
}

py::array_t<double> array4(const Vec4<double>& v) { return py::array_t<double>(4, v.data()); }

/// One tick's command as Python sees it.
struct PyCommand {
  ControlCommand<double> c;
  std::vector<std::string> diagnostic_names;
};

struct PyStepper {
  std::unique_ptr<Controller<double>> c;
  ControllerParameters parameters;
  bool reset_done = false;
};

PyStepper build(const PySpec& s) {
  PyStepper p;
  ConfigError e;
  p.c = make_controller(s.spec.parameters, &e);
  if (!p.c) throw py::value_error(e.message());
  p.parameters = s.spec.parameters;
  return p;
}

std::vector<std::string> diagnostic_names(const Controller<double>& c) {
  std::vector<std::string> v;
  for (int i = 0; i < c.diagnostic_count() && i < kMaxDiagnostics; ++i) v.push_back(c.diagnostic_name(i));
  return v;
}

// ---- plans ---------------------------------------------------------------------------------------

struct PyPlan {
  Scenario<double> scenario;  ///< holds the plan's reference section
  ScenarioReference<double> reference;
  std::optional<ShapePlan<double>> shape;
};

PyPlan plan_from(const Scenario<double>& s) {
  PyPlan p;
  p.scenario = s;
  p.reference = s.reference_fn();
  if (s.reference.kind == ProfileKind::kShape) {
    auto shape = ShapePlan<double>::create(s.reference.shape, "reference.shape");
    if (!shape.ok()) throw py::value_error(shape.error().message());
    p.shape = shape.value();
  }
  return p;
}

PyPlan plan_from_dict(py::handle reference, double control_period) {
  nlohmann::json j = {{"reference", dict_json(reference, "reference")}, {"control_period_s", control_period}};
  return plan_from(scenario_from(j, "", "plan").file.scenario);
}

py::dict samples(const std::vector<Reference<double>>& r, py::array_t<double> t) {
  const py::ssize_t n = static_cast<py::ssize_t>(r.size());
  py::array_t<double> pos({n, py::ssize_t(3)}), vel({n, py::ssize_t(3)}), acc({n, py::ssize_t(3)}),
      jerk({n, py::ssize_t(3)}), snap({n, py::ssize_t(3)}), yaw(n), yaw_rate(n), yaw_acc(n);
  auto P = pos.mutable_unchecked<2>(), V = vel.mutable_unchecked<2>(), A = acc.mutable_unchecked<2>(),
       J = jerk.mutable_unchecked<2>(), S = snap.mutable_unchecked<2>();
  auto Y = yaw.mutable_unchecked<1>(), YR = yaw_rate.mutable_unchecked<1>(), YA = yaw_acc.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const Reference<double>& x = r[static_cast<std::size_t>(i)];
    for (int k = 0; k < 3; ++k) {
      P(i, k) = x.position(k);
      V(i, k) = x.velocity(k);
      A(i, k) = x.acceleration(k);
      J(i, k) = x.jerk(k);
      S(i, k) = x.snap(k);
    }
    Y(i) = x.yaw;
    YR(i) = x.yaw_rate;
    YA(i) = x.yaw_acceleration;
  }
  py::dict d;
  d["t"] = t;
  d["position"] = pos;
  d["velocity"] = vel;
  d["acceleration"] = acc;
  d["jerk"] = jerk;
  d["snap"] = snap;
  d["yaw"] = yaw;
  d["yaw_rate"] = yaw_rate;
  d["yaw_acceleration"] = yaw_acc;
  return d;
}

py::array_t<double> times(py::handle h) {
  using A = py::array_t<double, py::array::c_style | py::array::forcecast>;
  if (py::isinstance<py::str>(h) || h.is_none() || py::isinstance<py::dict>(h))
    throw py::type_error("t: expected an array of times (s), got a " + type_name(h));
  A a;
  try {
    a = A::ensure(h);
  } catch (const py::error_already_set&) {
  }
  if (!a) throw py::type_error("t: expected an array of times (s), got a " + type_name(h));
  if (a.ndim() > 1) throw py::value_error("t: expected a 1-D array of times, got " + std::to_string(a.ndim()) + " dimensions");
  for (py::ssize_t i = 0; i < a.size(); ++i)
    if (!std::isfinite(a.data()[i]))
      throw py::value_error("t[" + std::to_string(i) + "] = " + std::to_string(a.data()[i]) + ": must be finite");
  return a.ndim() == 0 ? A(py::array(a).attr("reshape")(1)) : a;
}

const char* kProfileNames[] = {"paper", "figure-eight", "hold", "waypoints", "shape", "polynomial", "track"};

py::dict sample_plan(const PyPlan& p, py::handle t_in) {
  const py::array_t<double> t = times(t_in);
  std::vector<Reference<double>> r(static_cast<std::size_t>(t.size()));
  const ScenarioReference<double>& ref = p.reference;
  const PiecewisePolynomial<double>* pp = ref.piecewise();
  if (!pp && !p.shape)
    throw py::value_error(std::string("reference.profile = \"") + kProfileNames[static_cast<int>(ref.kind)] +
                          "\": a profile of ticks, not a plan in time (sample_ticks gives its ticks)");
  for (py::ssize_t i = 0; i < t.size(); ++i)
    r[static_cast<std::size_t>(i)] = pp ? pp->at(t.data()[i]) : p.shape->at(t.data()[i]);
  return samples(r, t);
}

py::dict sample_ticks(const PyPlan& p, py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> k) {
  if (k.ndim() != 1) throw py::value_error("k: expected a 1-D array of ticks");
  std::vector<Reference<double>> r(static_cast<std::size_t>(k.size()));
  py::array_t<double> t(k.size());
  for (py::ssize_t i = 0; i < k.size(); ++i) {
    if (k.data()[i] < 0) throw py::value_error("k[" + std::to_string(i) + "] = " + std::to_string(k.data()[i]) + ": must be >= 0");
    r[static_cast<std::size_t>(i)] = p.reference(k.data()[i]);
    t.mutable_data()[i] = static_cast<double>(k.data()[i]) * p.scenario.control_period;
  }
  return samples(r, t);
}

// ---- flights -------------------------------------------------------------------------------------

python::LogOptions log_options(bool keep, int decimate, py::handle columns) {
  python::LogOptions o;
  o.keep = keep;
  if (decimate < 1) throw py::value_error("decimate = " + std::to_string(decimate) + ": must be >= 1");
  o.decimate = decimate;
  if (!columns.is_none()) {
    if (py::isinstance<py::str>(columns)) throw py::type_error("columns: expected a list of column names, got a str");
    for (py::handle c : columns) {
      if (!py::isinstance<py::str>(c)) throw py::type_error("columns: a " + type_name(c) + " is not a column name");
      o.columns.push_back(c.cast<std::string>());
    }
  }
  return o;
}

/// The kept columns as numpy arrays that share the flight's buffer (whole-number columns as int64).
py::object log_arrays(const std::shared_ptr<python::ColumnData>& log) {
  if (!log) return py::none();
  auto* owner = new std::shared_ptr<python::ColumnData>(log);
  py::capsule base(owner, [](void* p) { delete static_cast<std::shared_ptr<python::ColumnData>*>(p); });
  py::dict d;
  for (std::size_t c = 0; c < log->names.size(); ++c) {
    const double* column = log->data.data() + static_cast<std::int64_t>(c) * log->capacity;
    if (log->integer[c]) {
      py::array_t<std::int64_t> a(log->rows);
      for (std::int64_t i = 0; i < log->rows; ++i) a.mutable_data()[i] = static_cast<std::int64_t>(column[i]);
      d[py::str(log->names[c])] = a;
    } else {
      py::array_t<double> a({log->rows}, {static_cast<py::ssize_t>(sizeof(double))}, column, base);
      py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
      d[py::str(log->names[c])] = a;
    }
  }
  return d;
}

py::tuple result_tuple(const python::FlightResult& r) {
  return py::make_tuple(r.ok, r.error, r.ok ? to_py(r.summary) : py::object(py::none()), log_arrays(r.log));
}

/// Runs `work` on a thread of its own while this one, without the interpreter's lock, wakes every
/// 0.1 s to call `progress(done)` and to see Ctrl-C (which sets `cancel`; KeyboardInterrupt is
/// raised when the work has stopped). A Python exception of `progress` cancels too and is raised.
void run_released(const std::function<void()>& work, std::atomic<int>* done, py::object progress,
                  std::atomic<bool>* cancel) {
  std::exception_ptr failure;
  std::mutex m;
  std::condition_variable cv;
  bool finished = false, interrupted = false;
  PyObject *etype = nullptr, *evalue = nullptr, *etrace = nullptr;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        work();
      } catch (...) {
        failure = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(m);
      finished = true;
      cv.notify_all();
    });
    int shown = -1;
    for (;;) {
      std::unique_lock<std::mutex> lock(m);
      cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return finished; });
      const bool end = finished;
      lock.unlock();
      if (!interrupted && !etype) {
        py::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) {
          PyErr_Fetch(&etype, &evalue, &etrace);
          cancel->store(true);
        } else if (!progress.is_none() && done && done->load() != shown) {
          shown = done->load();
          try {
            progress(shown);
          } catch (py::error_already_set& e) {
            e.restore();
            PyErr_Fetch(&etype, &evalue, &etrace);
            cancel->store(true);
          }
        }
      }
      if (end) break;
    }
    worker.join();
  }
  if (etype) {
    PyErr_Restore(etype, evalue, etrace);
    throw py::error_already_set();
  }
  if (failure) std::rethrow_exception(failure);
}

std::uint64_t seed_of(py::handle h, const ScenarioFile& f) {
  if (h.is_none()) return f.scenario.seeds.front();
  if (PyBool_Check(h.ptr()) || !PyIndex_Check(h.ptr()))
    throw py::type_error("seed: expected an int, got a " + type_name(h));
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(h.ptr()));
  const unsigned long long v = PyLong_AsUnsignedLongLong(i.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    throw py::value_error("seed = " + py::str(h).cast<std::string>() + ": must be in [0, 2^64)");
  }
  return v;
}

int threads_of(py::handle h) {
  if (h.is_none()) return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (PyBool_Check(h.ptr()) || !PyIndex_Check(h.ptr())) throw py::type_error("threads: expected an int, got a " + type_name(h));
  const long long v = py::reinterpret_steal<py::int_>(PyNumber_Index(h.ptr())).cast<long long>();
  if (v < 1 || v > 1024) throw py::value_error("threads = " + std::to_string(v) + ": must be in [1, 1024]");
  return static_cast<int>(v);
}

py::tuple fly(const PyScenario& s, const PySpec& c, py::handle seed, bool keep, int decimate, py::handle columns) {
  const python::LogOptions o = log_options(keep, decimate, columns);
  const std::uint64_t sd = seed_of(seed, s.file);
  python::FlightResult r;
  {
    py::gil_scoped_release release;
    r = python::fly(s.file, c.spec, sd, o);
  }
  return result_tuple(r);
}

py::list fly_many(py::sequence items, py::handle threads, bool keep, int decimate, py::handle columns, py::object progress) {
  const python::LogOptions o = log_options(keep, decimate, columns);
  const int n_threads = threads_of(threads);
  std::vector<python::FlightRequest> requests;
  std::vector<py::object> held;  // the items' objects, alive while the batch flies
  std::size_t i = 0;
  for (py::handle item : items) {
    const std::string at = "items[" + std::to_string(i++) + "]";
    if (!py::isinstance<py::tuple>(item) && !py::isinstance<py::list>(item))
      throw py::type_error(at + ": expected (scenario, controller, seed), got a " + type_name(item));
    py::sequence t = py::reinterpret_borrow<py::sequence>(item);
    if (t.size() != 3) throw py::value_error(at + ": expected (scenario, controller, seed), got " + std::to_string(t.size()) + " values");
    if (!py::isinstance<PyScenario>(t[0])) throw py::type_error(at + "[0]: expected a Scenario, got a " + type_name(t[0]));
    if (!py::isinstance<PySpec>(t[1])) throw py::type_error(at + "[1]: expected a ControllerSpec, got a " + type_name(t[1]));
    const PyScenario& s = t[0].cast<const PyScenario&>();
    const PySpec& c = t[1].cast<const PySpec&>();
    std::uint64_t sd = 0;
    try {
      sd = seed_of(t[2], s.file);
    } catch (py::type_error& e) {
      throw py::type_error(at + "[2]: " + e.what());
    } catch (py::value_error& e) {
      throw py::value_error(at + "[2]: " + e.what());
    }
    std::string error;
    if (!python::check_log_columns(c.spec, o, &error)) throw py::value_error(at + ": " + error);
    requests.push_back({&s.file, &c.spec, sd});
    held.push_back(py::reinterpret_borrow<py::object>(item));
  }
  std::vector<python::FlightResult> results;
  std::atomic<int> done{0};
  std::atomic<bool> cancel{false};
  run_released([&] { results = python::fly_many(requests, n_threads, o, &done, &cancel); }, &done, progress, &cancel);
  py::list out;
  for (const python::FlightResult& r : results) out.append(result_tuple(r));
  return out;
}

// ---- the protocol and the suite ------------------------------------------------------------------

struct PyRun {
  TrainingRun run;
  std::string folder;
};

std::vector<ScenarioFile> protocol_flights(const std::string& folder) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) throw MissingFile(folder + ": no such folder of protocol flights");
  std::vector<ScenarioFile> flights;
  std::string error;
  if (!load_protocol_flights(folder, &flights, &error)) throw py::value_error(trimmed(error));
  return flights;
}

std::vector<PyRun> training(const std::string& folder) {
  std::vector<PyRun> out;
  std::error_code ec;
  const std::string absolute = std::filesystem::absolute(folder, ec).string();
  for (const TrainingRun& r : training_runs(protocol_flights(folder))) out.push_back({r, ec ? folder : absolute});
  return out;
}

std::vector<PyScenario> evaluation(const std::string& folder) {
  std::vector<PyScenario> out;
  std::error_code ec;
  const std::string absolute = std::filesystem::absolute(folder, ec).string();
  for (const ScenarioFile& f : protocol_flights(folder)) out.push_back({f, ec ? folder : absolute});
  return out;
}

std::vector<TrainingRun> runs_of(const std::vector<PyRun>& runs) {
  std::vector<TrainingRun> v;
  for (const PyRun& r : runs) v.push_back(r.run);
  return v;
}

py::dict parts_dict(const ObjectiveParts& o) {
  py::dict d;
  d["J"] = o.J;
  d["tracking"] = o.tracking;
  d["effort"] = o.effort;
  d["penalty"] = o.penalty;
  d["diverged"] = o.diverged;
  return d;
}

py::tuple score_state(const RunScore& s) {
  return py::make_tuple(s.ok, s.diverged, s.completed, s.rmse, s.effort, s.peak_tilt_rad, s.time_on_limit_fraction);
}

RunScore score_from(py::tuple t) {
  if (t.size() != 7) throw py::value_error("RunScore: expected 7 values");
  RunScore s;
  s.ok = t[0].cast<bool>();
  s.diverged = t[1].cast<bool>();
  s.completed = t[2].cast<double>();
  s.rmse = t[3].cast<double>();
  s.effort = t[4].cast<double>();
  s.peak_tilt_rad = t[5].cast<double>();
  s.time_on_limit_fraction = t[6].cast<double>();
  return s;
}

py::tuple scenario_state(const PyScenario& s) {
  return py::make_tuple(scenario_to_json(s.file).dump(), s.folder);
}

PyScenario scenario_from_state(py::tuple t) {
  if (t.size() != 2) throw py::value_error("Scenario: expected 2 values");
  return scenario_from(nlohmann::json::parse(t[0].cast<std::string>()), t[1].cast<std::string>(), "(pickled)");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "helicontrol's compiled core: the tool layer of src/tool/ (docs/python.md)";
  if (!python::registration_errors().empty()) {  // HELICONTROL_PYTHON_CONTROLLERS (registration.hpp)
    std::string reasons;
    for (const std::string& e : python::registration_errors()) reasons += "\n" + e;
    throw py::import_error("helicontrol: a controller of HELICONTROL_PYTHON_CONTROLLERS was refused:" + reasons);
  }
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const MissingFile& e) {
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    }
  });

  py::class_<PyScenario>(m, "Scenario", "A scenario (docs/scenarios.md): what a scenario file holds.")
      .def_static("load", &load_scenario, py::arg("path"), "Reads a scenario file.")
      .def_static("builtin", &builtin, py::arg("name"), "\"paper-benchmark\" or \"tuning\".")
      .def_static("from_dict", [](py::handle d, const std::string& folder) { return scenario_from(dict_json(d, "scenario"), folder, "(dict)"); },
                  py::arg("d"), py::arg("folder") = "", "A scenario from a dict with the file's keys.")
      .def("to_dict", [](const PyScenario& s) { return to_py(scenario_to_json(s.file)); },
           "Every key, as `heli-sim scenario` writes them.")
      .def("changed", &changed, py::arg("changes"), "A copy with the changes (the file's keys, merged).")
      .def("controller", &scenario_controller, py::arg("name") = "", py::arg("preset") = "", py::arg("gains") = py::none(),
           py::arg("latency_ticks") = -1, "The scenario's controller section with these on top, as heli-sim run reads it.")
      .def("plan", [](const PyScenario& s) { return plan_from(s.file.scenario); }, "The scenario's reference.")
      .def_property_readonly("name", [](const PyScenario& s) { return s.file.name; })
      .def_property_readonly("description", [](const PyScenario& s) { return s.file.description; })
      .def_property_readonly("folder", [](const PyScenario& s) { return s.folder; })
      .def_property_readonly("duration_s", [](const PyScenario& s) { return s.file.scenario.duration_s; })
      .def_property_readonly("control_period_s", [](const PyScenario& s) { return s.file.scenario.control_period; })
      .def_property_readonly("ticks", [](const PyScenario& s) { return s.file.scenario.ticks(); })
      .def_property_readonly("seeds", [](const PyScenario& s) { return s.file.scenario.seeds; })
      .def_property_readonly("controller_section", [](const PyScenario& s) { return to_py(s.file.controller); })
      .def("__repr__", [](const PyScenario& s) { return "<helicontrol.Scenario \"" + s.file.name + "\">"; })
      .def(py::pickle(&scenario_state, &scenario_from_state));

  py::class_<PySpec>(m, "ControllerSpec", "A controller of the table with its parameters: a scenario's controller section.")
      .def_static("from_section", [](py::handle d) { return spec_from_section(dict_json(d, "controller")); }, py::arg("section"))
      .def_property_readonly("name", [](const PySpec& s) { return std::string(controller_name(s.spec.controller)); })
      .def_property_readonly("preset", [](const PySpec& s) { return s.spec.preset; })
      .def_property_readonly("id", [](const PySpec& s) { return std::string(controller_name(s.spec.controller)) + "/" + s.spec.preset; })
      .def_property_readonly("section", [](const PySpec& s) { return to_py(s.section); })
      .def_property_readonly("latency_ticks", [](const PySpec& s) { return latency_ticks(s.spec.parameters); })
      .def_property_readonly("has_latency_compensation", [](const PySpec& s) { return has_latency_options(s.spec.parameters); })
      .def("knobs", [](const PySpec& s) { return to_py(knobs_to_json(s.spec.parameters)); }, "Every knob's value.")
      .def("limits", [](const PySpec& s) { return limits_dict(s.spec.parameters); }, "The input box (N, rad).")
      .def("log_columns", [](const PySpec& s) {
        ConfigError e;
        auto c = make_controller(s.spec.parameters, &e);
        if (!c) throw py::value_error(e.message());
        return python::log_column_names(*c);
      })
      .def("build", &build, "A controller to step from Python.")
      .def("__repr__", [](const PySpec& s) { return "<helicontrol.ControllerSpec " + s.section.dump() + ">"; })
      .def(py::pickle([](const PySpec& s) { return py::make_tuple(s.section.dump()); },
                      [](py::tuple t) { return spec_from_section(nlohmann::json::parse(t[0].cast<std::string>())); }));

  py::class_<PyCommand>(m, "Command", "What the controller decided at one tick: [T_m, T_t, a1s, b1s] (N, N, rad, rad).")
      .def_property_readonly("commanded", [](const PyCommand& c) { return array4(c.c.commanded); })
      .def_property_readonly("saturated", [](const PyCommand& c) { return array4(c.c.saturated); })
      .def_property_readonly("applied", [](const PyCommand& c) { return array4(c.c.applied); })
      .def_property_readonly("status", [](const PyCommand& c) { return c.c.status; })
      .def_property_readonly("rejected_ticks", [](const PyCommand& c) { return c.c.rejected_ticks; })
      .def_property_readonly("diagnostics", [](const PyCommand& c) {
        py::dict d;
        for (std::size_t i = 0; i < c.diagnostic_names.size(); ++i) d[py::str(c.diagnostic_names[i])] = c.c.diagnostics[i];
        return d;
      });

  py::class_<PyStepper>(m, "Controller", "A controller driven tick by tick (interface/controller.hpp).")
      .def("reset", [](PyStepper& p, py::handle y) {
        const Measurement<double> meas = measurement(y);
        p.c->reset(meas);
        p.reset_done = true;
      }, py::arg("y"), "Restarts from the first measurement [position(3), velocity(3), euler(3), body_rate(3)].")
      .def("step", [](PyStepper& p, py::handle y, py::handle r) {
        const Measurement<double> meas = measurement(y);
        const Reference<double> ref = reference(r);
        if (!p.reset_done) throw py::value_error("step: call reset(y) first");
        PyCommand out;
        p.c->step(meas, ref, &out.c);
        out.diagnostic_names = diagnostic_names(*p.c);
        return out;
      }, py::arg("y"), py::arg("r"), "One tick: measurement y (12) and reference r (18) in, the command out.")
      .def_property_readonly("name", [](const PyStepper& p) { return std::string(p.c->name()); })
      .def_property_readonly("diagnostic_names", [](const PyStepper& p) { return diagnostic_names(*p.c); })
      .def("limits", [](const PyStepper& p) { return limits_dict(p.parameters); });

  py::class_<PyPlan>(m, "Plan", "A reference (docs/plans.md), sampled in time or per tick.")
      .def_static("from_dict", &plan_from_dict, py::arg("reference"), py::arg("control_period_s") = 0.004)
      .def_property_readonly("profile", [](const PyPlan& p) { return std::string(kProfileNames[static_cast<int>(p.reference.kind)]); })
      .def_property_readonly("control_period_s", [](const PyPlan& p) { return p.scenario.control_period; })
      .def("sample", &sample_plan, py::arg("t"), "The plan's own values at the times t (s).")
      .def("sample_ticks", &sample_ticks, py::arg("k"), "The reference the controller is given at the ticks k.");

  py::class_<RunScore>(m, "RunScore", "What the protocol's objective needs of one run.")
      .def_readonly("ok", &RunScore::ok)
      .def_readonly("diverged", &RunScore::diverged)
      .def_readonly("completed", &RunScore::completed)
      .def_readonly("rmse", &RunScore::rmse)
      .def_readonly("effort", &RunScore::effort)
      .def_readonly("peak_tilt_rad", &RunScore::peak_tilt_rad)
      .def_readonly("time_on_limit_fraction", &RunScore::time_on_limit_fraction)
      .def(py::pickle(&score_state, &score_from));

  py::class_<PyRun>(m, "TrainingRun", "One run of the protocol's training set: a flight on a corner plant.")
      .def_property_readonly("flight", [](const PyRun& r) { return r.run.flight; })
      .def_property_readonly("corner", [](const PyRun& r) { return r.run.corner; })
      .def_property_readonly("name", [](const PyRun& r) { return r.run.name; })
      .def_property_readonly("scenario", [](const PyRun& r) {
        PyScenario s;
        s.file.name = r.run.name;
        s.file.scenario = r.run.scenario;
        s.folder = r.folder;
        return s;
      })
      .def(py::pickle(
          [](const PyRun& r) {
            ScenarioFile f;
            f.name = r.run.name;
            f.scenario = r.run.scenario;
            return py::make_tuple(r.run.flight, r.run.corner, scenario_state({f, r.folder}));
          },
          [](py::tuple t) {
            const PyScenario s = scenario_from_state(t[2].cast<py::tuple>());
            return PyRun{{t[0].cast<int>(), t[1].cast<int>(), s.file.name, s.file.scenario}, s.folder};
          }));

  m.def("controllers", &controller_table, "The controller table: names, presets, knobs with their ranges, latency.");
  m.def("fly", &fly, py::arg("scenario"), py::arg("controller"), py::arg("seed"), py::arg("log"), py::arg("decimate"),
        py::arg("columns"));
  m.def("fly_many", &fly_many, py::arg("items"), py::arg("threads"), py::arg("log"), py::arg("decimate"),
        py::arg("columns"), py::arg("progress"));
  m.def("training_runs", &training, py::arg("folder"), "The training set of a protocol folder's training/ flights.");
  m.def("evaluation_flights", &evaluation, py::arg("folder"), "A protocol folder's evaluation/ flights.");
  m.def("fly_runs", [](const std::vector<PyRun>& runs, const PySpec& c, py::handle threads) {
    const int n = threads_of(threads);
    const std::vector<TrainingRun> v = runs_of(runs);
    py::gil_scoped_release release;
    return python::fly_runs(v, c.spec.parameters, n);
  }, py::arg("runs"), py::arg("controller"), py::arg("threads"));
  m.def("protocol_objective", [](const std::vector<PyRun>& runs, const std::vector<RunScore>& scores, double w) {
    if (runs.size() != scores.size())
      throw py::value_error("scores: " + std::to_string(scores.size()) + " scores for " + std::to_string(runs.size()) + " runs");
    if (!std::isfinite(w) || w < 0) throw py::value_error("w = " + std::to_string(w) + ": must be finite and >= 0");
    return parts_dict(protocol_objective(runs_of(runs), scores, w));
  }, py::arg("runs"), py::arg("scores"), py::arg("w"));
  m.def("run_suite", [](const std::vector<PyScenario>& flights, const std::vector<PySpec>& sets, py::handle threads, int shard,
                        int count) {
    if (count < 1 || shard < 0 || shard >= count)
      throw py::value_error("shard " + std::to_string(shard) + "/" + std::to_string(count) + ": needs 0 <= shard < count");
    const int n = threads_of(threads);
    std::vector<ScenarioFile> f;
    for (const PyScenario& s : flights) f.push_back(s.file);
    std::vector<ControllerSet> c;
    for (const PySpec& s : sets) c.push_back({s.spec.controller, s.spec.preset, s.spec.parameters});
    nlohmann::json runs;
    std::string error;
    bool ok = false;
    {
      py::gil_scoped_release release;
      ok = python::run_suite(f, c, n, shard, count, &runs, &error);
    }
    if (!ok) throw py::value_error(error);
    return to_py(runs);
  }, py::arg("flights"), py::arg("sets"), py::arg("threads"), py::arg("shard"), py::arg("count"));
  m.def("suite_summary", [](py::handle runs, const std::vector<std::string>& flights, const std::vector<std::string>& sets,
                            const std::vector<std::string>& compared) {
    return to_py(suite_summary(to_json(runs, "runs"), flights, sets, compared));
  }, py::arg("runs"), py::arg("flights"), py::arg("sets"), py::arg("compared"));
  m.def("compared_suite_sets", &compared_suite_sets, py::arg("sets"));
  m.def("suite_sets", [] {
    std::vector<PySpec> v;
    for (const ControllerSet& c : margin_default_sets())
      v.push_back(spec_from_section({{"name", controller_name(c.controller)}, {"preset", c.preset}}));
    return v;
  }, "The suite's gain sets (heli-sim suite's).");
  m.def("protocol_weights", &protocol_weights);
  m.attr("balanced_weight") = kBalancedWeight;
  m.attr("protocol_version") = kProtocolVersion;
  py::dict bits;
  bits["measurement_rejected"] = ControllerStatus::kMeasurementRejected;
  bits["bad_position"] = ControllerStatus::kBadPosition;
  bits["bad_velocity"] = ControllerStatus::kBadVelocity;
  bits["bad_euler"] = ControllerStatus::kBadEuler;
  bits["bad_body_rate"] = ControllerStatus::kBadBodyRate;
  bits["bad_reference"] = ControllerStatus::kBadReference;
  bits["attitude_out_of_domain"] = ControllerStatus::kAttitudeOutOfDomain;
  bits["degraded"] = ControllerStatus::kDegraded;
  bits["prediction_clipped"] = ControllerStatus::kPredictionClipped;
  m.attr("status_bits") = bits;
}
