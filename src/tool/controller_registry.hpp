// The table of controllers as the tools see them (docs/extending.md): every place of heli-sim
// that depends on which controller it runs reads one entry of this table: the command line and
// the scenario reader (names, presets, gains), the tuner (knobs and their ranges), the header
// generators (how a knob is written in C++), Table I, the suite, the margins, the campaigns and
// the regions of attraction (construction, input box, latency options).
//
// The table is open: heli-sim's own controllers are registered by the tool itself
// (tool/builtin_controllers.hpp), and a project that links the installed `helicontrol::sim`
// library registers its own with register_controller() before it calls heli_sim_main()
// (tool/heli_sim_main.hpp). This header is all such a project needs: it does not include the
// built-in controllers.
//
// A knob is one scalar of a controller's parameter struct that a preset file may set and the
// tuner may change, with the range it must lie in. The same entry serves four purposes, so they
// cannot disagree: reading preset overrides from JSON, writing presets, the tuner's search space,
// and the generated preset headers.
#pragma once

#include <any>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "helicontrol/control/latency.hpp"
#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/types.hpp"
#include "helicontrol/interface/controller.hpp"
#include "tool/json_reader.hpp"

namespace helicontrol::tool {

struct ControllerEntry;

/// A controller of the table: the address of its entry (the table never moves an entry).
using ControllerId = const ControllerEntry*;

/// The parameters of one controller: which controller, and a value of its own parameter struct
/// (the type its entry was registered with; as<P>() reads it).
struct ControllerParameters {
  ControllerId controller = nullptr;
  std::any value;

  template <typename P> P& as() { return *checked(std::any_cast<P>(&value)); }
  template <typename P> const P& as() const { return *checked(std::any_cast<P>(&value)); }

 private:
  template <typename T> static T* checked(T* p) {
    if (!p) {  // a programming error of the tool, never an input error
      std::fprintf(stderr, "ControllerParameters::as: not the controller's parameter type\n");
      std::abort();
    }
    return p;
  }
};

/// One tunable scalar: its key, its range, what it sets and how it is read, written and spelt in
/// a generated header. Built by KnobsOf<P>::field / elements / vector below from one mention of
/// the parameter it sets, so that the accessors and the header's C++ cannot disagree.
struct Knob {
  const char* key;
  const char* unit;
  double lo, hi;
  std::string sets;  ///< the parameter(s) it writes, for the knob table (`heli-sim knobs`)
  std::string note;  ///< what those are, where the name does not say it
  std::function<double(const ControllerParameters&)> get;
  std::function<void(ControllerParameters*, double)> set;
  std::string cpp;  ///< C++ assignment with one %.17g, for the generated header
  /// A knob of an optional DI-ENMPC refinement (docs/di_enmpc.md, "Refinements"): settable in a
  /// preset file, searched by the tuner only from a start preset that has the refinements on.
  bool refinement = false;
};

/// The knobs of the controller whose parameter struct is `P`. `at` is one generic accessor
/// `[](auto& p) -> auto& { return p.member; }`, used for reading and writing alike; `path` is the
/// same member as the header's C++ spells it (HELICONTROL_KNOB_AT writes both from one mention).
template <typename P> struct KnobsOf {
  /// A scalar member.
  template <typename At>
  static Knob field(const char* key, const char* unit, double lo, double hi, const char* path, At at,
                    bool refinement = false) {
    return {key,
            unit,
            lo,
            hi,
            path,
            "",
            [at](const ControllerParameters& p) { return static_cast<double>(at(p.as<P>())); },
            [at](ControllerParameters* p, double v) { at(p->as<P>()) = v; },
            std::string("p.") + path + " = S(%.17g);",
            refinement};
  }
  /// Some elements of a vector member, all set to the value; it reads back the last of them.
  template <typename At>
  static Knob elements(const char* key, const char* unit, double lo, double hi, const char* path, At at,
                       std::vector<int> indices, const char* what) {
    std::string sets, cpp;
    for (int i : indices) {
      const std::string element = std::string(path) + "(" + std::to_string(i) + ")";
      sets += (sets.empty() ? "" : ", ") + element;
      cpp += "p." + element + " = ";
    }
    return {key,
            unit,
            lo,
            hi,
            sets,
            what,
            [at, i = indices.back()](const ControllerParameters& p) { return static_cast<double>(at(p.as<P>())(i)); },
            [at, indices](ControllerParameters* p, double v) {
              for (int i : indices) at(p->as<P>())(i) = v;
            },
            cpp + "S(%.17g);",
            false};
  }
  /// Every element of a Vec3 member set to the value; it reads back element 0.
  template <typename At>
  static Knob vector(const char* key, const char* unit, double lo, double hi, const char* path, At at) {
    return {key,
            unit,
            lo,
            hi,
            path,
            "all three",
            [at](const ControllerParameters& p) { return static_cast<double>(at(p.as<P>())(0)); },
            [at](ControllerParameters* p, double v) { at(p->as<P>()) = Eigen::Vector3d::Constant(v); },
            std::string("p.") + path + " = Vec3<S>::Constant(S(%.17g));",
            false};
  }
};

/// A member path once, as the header's C++ and as the accessor of the knob.
#define HELICONTROL_KNOB_AT(path) #path, [](auto& p) -> auto& { return p.path; }

/// A named parameter set of a controller.
struct Preset {
  std::string name;
  /// A row of Table I and of the campaigns' default sets (docs/results.md); else a preset of the
  /// robustness work or of a protocol, accepted wherever a preset is named.
  bool table1 = false;
  std::function<void(ControllerParameters*)> apply;
  /// Where the preset comes from, the benchmark table's "origin" column (docs/protocol.md): "paper",
  /// "first protocol", "v1", "first principles", ...
  std::string origin;
  /// False for a preset known not to fly (DI-ENMPC's literal paper gains diverge in 1.4 s,
  /// docs/results.md): the campaigns' default sets leave it out.
  bool flies = true;
};

/// A preset the tuner starts from, and how a generated header spells it. An empty `preset`: the
/// controller takes no part in that tuning.
struct TuningStart {
  std::string preset;  ///< its name among the presets
  std::string label;   ///< in the header's comment ("the paper_fixed preset")
  std::string cpp;     ///< the header's initialiser
  std::string header;  ///< a header the initialiser needs beyond the entry's cpp_header ("": none)
};

/// The limits of the input box every controller's saturation uses, and the attitude references'
/// limits where the controller has them (0: none), which the plan report holds a plan against.
struct InputLimits {
  double T_min = 0, M_t = 0;
  Vec3<double> M_r = Vec3<double>::Zero();
  double roll_max = 0, pitch_max = 0;  ///< rad
};

/// One controller as the tools see it.
struct ControllerEntry {
  std::string name;          ///< the command line's and the files' name
  std::string cpp_type;      ///< the parameter struct's template, in a generated header
  std::string cpp_function;  ///< the preset function's name after its prefix (tuned_, robust_)
  std::string cpp_header;    ///< the header declaring both, as a generated header includes it
  std::vector<Preset> presets;  ///< Table I's first, in their order
  std::vector<Knob> knobs;
  TuningStart tuning_start;  ///< the single-flight tuning (tuned_presets.hpp)
  TuningStart robust_start;  ///< the corner-plant tuning (robust_presets.hpp)
  /// The other presets a search starts from (protocol version 3's labelled entries: docs/protocol.md,
  /// "What is compared"), spelt for its generated header (tool/protocol_v3.hpp).
  std::vector<TuningStart> other_starts;
  /// The first benchmark protocol whose tuning takes this controller (docs/protocol.md): 0, the
  /// first protocol (`heli-sim tune`: the tuned and robust presets); 1, version 1 (`heli-sim
  /// fronts` tunes every entry with at most 1); the cascaded PID joins with version 3.
  int first_protocol = 1;
  std::function<ConfigError(const ControllerParameters&)> validate;
  std::function<std::unique_ptr<Controller<double>>(const ControllerParameters&, ConfigError*)> make;
  std::function<InputLimits(const ControllerParameters&)> limits;
  /// Latency compensation (control/latency.hpp): the ticks the controller is told and the servo
  /// lags it assumes. Empty for a controller without the option: the tools then refuse a latency.
  std::function<void(ControllerParameters*, int)> set_latency_ticks;
  std::function<void(ControllerParameters*, const Vec4<double>&)> set_latency_servo_tau;
  std::function<int(const ControllerParameters&)> latency_ticks;
};

namespace registry_detail {

template <typename P, typename = void> struct HasInputBox : std::false_type {};
template <typename P>
struct HasInputBox<P, std::void_t<decltype(std::declval<const P&>().T_min()), decltype(std::declval<const P&>().M_t),
                                  decltype(std::declval<const P&>().M_r)>> : std::true_type {};

inline double first_element(double x) { return x; }
template <typename V> double first_element(const V& v) { return static_cast<double>(v(0)); }

template <typename P, typename = void> struct HasLatency : std::false_type {};
template <typename P>
struct HasLatency<P, std::void_t<decltype(std::declval<P&>().latency_ticks = 0),
                                 decltype(std::declval<P&>().latency_servo_tau = Vec4<double>())>> : std::true_type {};

/// The table itself. The built-in controllers are registered on first use (defined by
/// tool/builtin_controllers.hpp, compiled into the helicontrol_sim library).
void register_builtin_controllers(std::deque<ControllerEntry>* table);

inline std::deque<ControllerEntry>& table() {
  static std::deque<ControllerEntry> t = [] {
    std::deque<ControllerEntry> d;
    register_builtin_controllers(&d);
    return d;
  }();
  return t;
}

}  // namespace registry_detail

/// An entry for the parameter struct `P` (validate() const returning ConfigError; T_min(), M_t and
/// M_r for the input box, unless `limits` is set afterwards) and the controller class `C`
/// (static Expected<C> create(const P&)), named `name`. The caller adds presets and knobs; the
/// latency options are wired when P has latency_ticks and latency_servo_tau.
template <typename P, typename C> ControllerEntry make_entry(std::string name) {
  ControllerEntry e;
  e.name = std::move(name);
  e.validate = [](const ControllerParameters& p) { return p.as<P>().validate(); };
  e.make = [](const ControllerParameters& p, ConfigError* error) -> std::unique_ptr<Controller<double>> {
    auto expected = C::create(p.as<P>());
    if (!expected.ok()) {
      *error = expected.error();
      return nullptr;
    }
    return std::make_unique<C>(std::move(expected.value()));
  };
  if constexpr (registry_detail::HasInputBox<P>::value) {
    e.limits = [](const ControllerParameters& p) {
      const P& q = p.as<P>();
      InputLimits l;
      l.T_min = static_cast<double>(q.T_min());
      l.M_t = registry_detail::first_element(q.M_t);
      l.M_r = q.M_r.template cast<double>();
      return l;
    };
  }
  if constexpr (registry_detail::HasLatency<P>::value) {
    e.set_latency_ticks = [](ControllerParameters* p, int ticks) { p->as<P>().latency_ticks = ticks; };
    e.set_latency_servo_tau = [](ControllerParameters* p, const Vec4<double>& tau) { p->as<P>().latency_servo_tau = tau; };
    e.latency_ticks = [](const ControllerParameters& p) { return p.as<P>().latency_ticks; };
  }
  return e;
}

/// A preset of the entry for `P`: `make()` returns the parameter struct.
template <typename P, typename F>
Preset make_preset(std::string name, bool table1, std::string origin, F make, bool flies = true) {
  return {std::move(name), table1, [make](ControllerParameters* p) { p->value = P(make()); }, std::move(origin),
          flies};
}

/// Adds a controller to the table (after the built-in ones, in the order of the calls) and returns
/// its id. Call it before heli_sim_main(). Refused (nullptr, the table unchanged, the reason in
/// *error) for a name already in the table or that is not a plain word (letters, digits, '-', '_':
/// it names files and "CONTROLLER/PRESET" sets), an entry without presets, or without validate,
/// make or limits.
inline ControllerId register_controller(ControllerEntry e, std::string* error) {
  const auto refuse = [&](const std::string& why) -> ControllerId {
    if (error) *error = "controller \"" + e.name + "\": " + why;
    return nullptr;
  };
  if (e.name.empty()) return refuse("a controller needs a name");
  for (char ch : e.name)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_'))
      return refuse("a name is letters, digits, '-' and '_' only");
  for (const ControllerEntry& c : registry_detail::table())
    if (c.name == e.name) return refuse("the name is already in the table");
  if (e.presets.empty()) return refuse("an entry needs at least one preset");
  if (!e.validate || !e.make || !e.limits) return refuse("an entry needs validate, make and limits");
  for (const Preset& p : e.presets)
    if (p.name.empty() || p.name.find('/') != std::string::npos || !p.apply)
      return refuse("preset \"" + p.name + "\" needs a name without '/' and an apply function");
  registry_detail::table().push_back(std::move(e));
  return &registry_detail::table().back();
}

/// Every controller, in the table's order.
inline std::vector<ControllerId> all_controllers() {
  std::vector<ControllerId> v;
  for (const ControllerEntry& c : registry_detail::table()) v.push_back(&c);
  return v;
}

inline const char* controller_name(ControllerId k) { return k->name.c_str(); }

/// The controller of that name; nullptr when there is none.
inline ControllerId find_controller(const std::string& name) {
  for (const ControllerEntry& c : registry_detail::table())
    if (c.name == name) return &c;
  return nullptr;
}

inline bool controller_from_name(const std::string& s, ControllerId* k) {
  const ControllerId c = find_controller(s);
  if (c) *k = c;
  return c != nullptr;
}

/// The controllers' names, each in quotes or not, joined by ", ".
inline std::string controller_names(bool quoted) {
  std::string s;
  for (ControllerId c : all_controllers())
    s += (s.empty() ? "" : ", ") + (quoted ? "\"" + c->name + "\"" : c->name);
  return s;
}

inline const std::vector<Knob>& knobs(ControllerId kind) { return kind->knobs; }

/// The preset names of Table I (docs/results.md).
inline std::vector<std::string> preset_names(ControllerId kind) {
  std::vector<std::string> v;
  for (const Preset& p : kind->presets)
    if (p.table1) v.push_back(p.name);
  return v;
}

/// The presets of the robustness work and of the protocols (docs/robustness.md, docs/protocol.md),
/// accepted wherever a preset is named but not rows of Table I.
inline std::vector<std::string> robustness_preset_names(ControllerId kind) {
  std::vector<std::string> v;
  for (const Preset& p : kind->presets)
    if (!p.table1) v.push_back(p.name);
  return v;
}

/// Every preset name a controller accepts.
inline std::vector<std::string> all_preset_names(ControllerId kind) {
  std::vector<std::string> v = preset_names(kind);
  for (const std::string& n : robustness_preset_names(kind)) v.push_back(n);
  return v;
}

/// The start named `preset` among the controller's tuning, robust and other starts; null if none.
inline const TuningStart* find_tuning_start(ControllerId kind, const std::string& preset) {
  if (kind->tuning_start.preset == preset) return &kind->tuning_start;
  if (kind->robust_start.preset == preset) return &kind->robust_start;
  for (const TuningStart& s : kind->other_starts)
    if (s.preset == preset) return &s;
  return nullptr;
}

inline const Preset* find_preset(ControllerId kind, const std::string& preset) {
  for (const Preset& p : kind->presets)
    if (p.name == preset) return &p;
  return nullptr;
}

/// The parameters of a named preset; false for an unknown name.
inline bool preset_parameters(ControllerId kind, const std::string& preset, ControllerParameters* out) {
  const Preset* p = find_preset(kind, preset);
  if (!p) return false;
  ControllerParameters c;
  c.controller = kind;
  p->apply(&c);
  *out = std::move(c);
  return true;
}

/// The parameters of "CONTROLLER/PRESET"; false when either is unknown.
inline bool preset_parameters(const std::string& controller, const std::string& preset, ControllerParameters* out) {
  const ControllerId k = find_controller(controller);
  return k && preset_parameters(k, preset, out);
}

/// Applies a JSON object of knob values ({"eps_t": 1.2, ...}) with range checks and key paths.
inline void apply_knobs(JsonObject o, ControllerParameters* p) {
  for (const Knob& k : knobs(p->controller)) {
    double v = 0;
    if (o.number(k.key, &v, Range::closed(k.lo, k.hi))) k.set(p, v);
  }
  o.finish();
}

inline nlohmann::json knobs_to_json(const ControllerParameters& p) {
  nlohmann::json j = nlohmann::json::object();
  for (const Knob& k : knobs(p.controller)) j[k.key] = k.get(p);
  return j;
}

/// Checks the parameters with the controller's own validate().
inline ConfigError validate(const ControllerParameters& p) { return p.controller->validate(p); }

/// Builds the controller; nullptr with `*error` set when the parameters are refused.
inline std::unique_ptr<Controller<double>> make_controller(const ControllerParameters& p, ConfigError* error) {
  return p.controller->make(p, error);
}

/// The input box of the parameters' controller.
inline InputLimits input_limits(const ControllerParameters& p) { return p.controller->limits(p); }

/// True when the parameters' controller has the latency options (control/latency.hpp).
inline bool has_latency_options(const ControllerParameters& p) {
  return static_cast<bool>(p.controller->set_latency_ticks);
}

/// The latency the controller of `p` is told (control/latency.hpp; 0: no compensation). Without
/// the options these do nothing and it is told 0.
inline void set_latency_ticks(ControllerParameters* p, int ticks) {
  if (p->controller->set_latency_ticks) p->controller->set_latency_ticks(p, ticks);
}
inline void set_latency_servo_tau(ControllerParameters* p, const Vec4<double>& tau) {
  if (p->controller->set_latency_servo_tau) p->controller->set_latency_servo_tau(p, tau);
}
inline int latency_ticks(const ControllerParameters& p) {
  return p.controller->latency_ticks ? p.controller->latency_ticks(p) : 0;
}

/// The knob table (`heli-sim knobs`): every controller's knobs with their ranges and what they
/// set; as Markdown, the table of docs/results.md ("Tuning").
inline std::string knob_table(bool markdown) {
  std::string s = markdown ? "| controller | knob | range | unit | sets | tuner searches it |\n"
                             "|---|---|---|---|---|---|\n"
                           : "";
  char range[64];
  for (ControllerId c : all_controllers())
    for (const Knob& k : c->knobs) {
      std::snprintf(range, sizeof range, "[%g, %g]", k.lo, k.hi);
      const char* searched = k.refinement ? "when its start preset has it on" : "yes";
      if (markdown)
        s += "| " + c->name + " | `" + k.key + "` | " + range + " | " + k.unit + " | `" + k.sets + "`" +
             (k.note.empty() ? "" : " (" + k.note + ")") + " | " + searched + " |\n";
      else
        s += c->name + "  " + k.key + "  " + range + (*k.unit ? std::string(" ") + k.unit : "") + "  sets " + k.sets +
             (k.note.empty() ? "" : " (" + k.note + ")") + (k.refinement ? "  (refinement)" : "") + "\n";
    }
  return s;
}

/// The controller table as `heli-sim controllers` prints it: per controller its presets (Table I's
/// marked), where each comes from, its knobs and whether it has latency compensation.
inline std::string controller_table_text() {
  std::string s;
  for (ControllerId c : all_controllers()) {
    s += c->name + ": " + std::to_string(c->knobs.size()) + " knobs, latency compensation " +
         (c->set_latency_ticks ? "yes" : "no") + ", tuned from protocol " + std::to_string(c->first_protocol) +
         (c->first_protocol == 0 ? " (the first)" : "") + "\n";
    for (const Preset& p : c->presets)
      s += "  " + p.name + (p.table1 ? "  [Table I]" : "") + (p.origin.empty() ? "" : "  from " + p.origin) +
           (p.flies ? "" : "  (does not fly)") + "\n";
  }
  return s;
}

/// A controller section of a scenario or the command line: {"name": ..., "preset": ...,
/// "gains": {knob: value, ...}} (gains override the preset's knobs).
struct ControllerSpec {
  ControllerId controller = nullptr;  ///< nullptr: the table's first controller
  std::string preset = "tuned";
  ControllerParameters parameters;
};

inline bool controller_spec_from_json(const nlohmann::json& j, const std::string& path, ControllerSpec* spec,
                                      JsonErrors* errors) {
  JsonObject o(j, path, errors);
  if (!spec->controller) spec->controller = all_controllers().front();
  std::string name = controller_name(spec->controller);
  if (o.string("name", &name) && !controller_from_name(name, &spec->controller))
    errors->add(path + ".name", "\"" + name + "\" is not one of " + controller_names(true));
  o.string("preset", &spec->preset);
  if (!preset_parameters(spec->controller, spec->preset, &spec->parameters)) {
    std::string names;
    for (const std::string& n : all_preset_names(spec->controller)) names += (names.empty() ? "" : ", ") + n;
    errors->add(path + ".preset", "\"" + spec->preset + "\" is not a preset of " + controller_name(spec->controller) +
                                      " (" + names + ")");
    o.accept("gains");
    o.finish();
    return false;
  }
  if (o.has("gains")) apply_knobs(o.object("gains"), &spec->parameters);
  int latency = 0;
  const bool latency_key = o.has("latency_ticks") || o.has("latency_servo_tau_s");
  if (o.integer("latency_ticks", &latency, 0, kMaxLatencyTicks)) set_latency_ticks(&spec->parameters, latency);
  Vec4<double> servo_tau = Vec4<double>::Zero();
  if (o.vector("latency_servo_tau_s", 4, &servo_tau, Range::closed(0.0, 10.0)))
    set_latency_servo_tau(&spec->parameters, servo_tau);
  if (latency_key && !has_latency_options(spec->parameters))
    errors->add(path, std::string(controller_name(spec->controller)) + " has no latency compensation (latency_ticks, "
                      "latency_servo_tau_s)");
  o.finish();
  if (!errors->empty()) return false;
  const ConfigError e = validate(spec->parameters);
  if (!e.ok()) {
    errors->add(path, e.message());
    return false;
  }
  return true;
}

}  // namespace helicontrol::tool
