// Scenario files (docs/scenarios.md): JSON <-> helicontrol::Scenario<double>.
//
// Every key is optional and starts from the defaults of `Scenario<double>` (or of the base named
// by "base": "paper-benchmark" | "tuning"); unknown keys, wrong types and out-of-range values are
// refused with the key's path. After the per-key checks, the library's own validate() runs on the
// assembled simulation, whose field names are the same key paths.
#pragma once

#include <string>

#include "helicontrol/sim/scenario.hpp"
#include "tool/json_reader.hpp"

namespace helicontrol::tool {

/// A scenario file: the scenario plus its name, description and (optional) controller section,
/// which controllers.hpp reads.
struct ScenarioFile {
  std::string name = "unnamed";
  std::string description;
  Scenario<double> scenario;
  nlohmann::json controller;  ///< null when absent
};

namespace scenario_json_detail {

inline void read_channel(JsonObject o, SensorChannelParameters<double>* c) {
  o.vector("noise_sigma", 3, &c->noise_sigma, Range::non_negative());
  o.vector("bias", 3, &c->bias);
  o.vector("bias_walk_sigma", 3, &c->bias_walk_sigma, Range::non_negative());
  o.integer("delay_ticks", &c->delay_ticks, 0, kMaxSensorDelayTicks);
  o.finish();
}

inline nlohmann::json vec(const double* v, int n) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < n; ++i) a.push_back(v[i]);
  return a;
}
template <typename V> nlohmann::json vec(const V& v) { return vec(v.data(), static_cast<int>(v.size())); }

inline nlohmann::json channel_json(const SensorChannelParameters<double>& c) {
  return {{"noise_sigma", vec(c.noise_sigma)},
          {"bias", vec(c.bias)},
          {"bias_walk_sigma", vec(c.bias_walk_sigma)},
          {"delay_ticks", c.delay_ticks}};
}

}  // namespace scenario_json_detail

/// Reads a scenario from parsed JSON. Errors (with key paths) go to `errors`.
inline ScenarioFile scenario_from_json(const nlohmann::json& j, JsonErrors* errors) {
  using namespace scenario_json_detail;
  ScenarioFile f;
  JsonObject root(j, "", errors);
  int base = -1;
  if (root.choice("base", {"paper-benchmark", "tuning"}, &base))
    f.scenario = base == 0 ? Scenario<double>::paper_benchmark() : Scenario<double>::tuning();
  Scenario<double>& s = f.scenario;
  root.string("name", &f.name);
  root.string("description", &f.description);
  root.number("duration_s", &s.duration_s, Range::open(0.0, 36000.0));
  root.number("control_period_s", &s.control_period, Range::open(0.0, 1.0));
  root.integer("substeps", &s.substeps, 1, 1000);
  root.integer_list("seeds", &s.seeds, 0, std::numeric_limits<std::int64_t>::max(), 1, 1000);

  JsonObject ref = root.object("reference");
  int kind = static_cast<int>(s.reference.kind);
  if (ref.choice("profile", {"paper", "figure-eight", "hold"}, &kind)) s.reference.kind = static_cast<ProfileKind>(kind);
  int deriv = static_cast<int>(s.reference.derivatives);
  if (ref.choice("derivatives", {"analytic", "numerical"}, &deriv))
    s.reference.derivatives = static_cast<ReferenceDerivatives>(deriv);
  {
    JsonObject p = ref.object("paper");
    PaperProfile<double>& pp = s.reference.paper;
    p.vector("hold_position_m", 3, &pp.hold_position);
    p.number("circle_start_s", &pp.circle_start, Range::non_negative());
    p.number("circle_end_s", &pp.circle_end, Range::non_negative());
    p.number("radius_m", &pp.radius, Range::non_negative());
    p.number("omega_rad_s", &pp.omega);
    p.number("circle_altitude_z_m", &pp.circle_altitude_z);
    p.number("z_filter_omega_rad_s", &pp.z_filter_omega, Range::positive());
    p.finish();
    if (pp.circle_end < pp.circle_start) errors->add(p.path() + ".circle_end_s", "must be >= circle_start_s");
  }
  {
    JsonObject p = ref.object("figure_eight");
    FigureEightProfile<double>& fe = s.reference.figure_eight;
    p.vector("start_position_m", 3, &fe.start_position);
    p.number("start_yaw_rad", &fe.start_yaw);
    p.number("step_time_s", &fe.step_time, Range::non_negative());
    p.vector("step_position_m", 3, &fe.step_position);
    p.number("step_yaw_rad", &fe.step_yaw);
    p.number("eight_start_s", &fe.eight_start, Range::non_negative());
    p.number("eight_end_s", &fe.eight_end, Range::non_negative());
    p.number("amplitude_m", &fe.amplitude, Range::non_negative());
    p.number("omega_rad_s", &fe.omega);
    p.finish();
    if (!(fe.step_time <= fe.eight_start && fe.eight_start <= fe.eight_end))
      errors->add(p.path(), "needs step_time_s <= eight_start_s <= eight_end_s");
  }
  {
    JsonObject p = ref.object("hold");
    p.vector("position_m", 3, &s.reference.hold.position);
    p.number("yaw_rad", &s.reference.hold.yaw);
    p.finish();
  }
  ref.finish();

  JsonObject metrics = root.object("metrics");
  metrics.number("exclude_from_s", &s.window.exclude_from_s);
  metrics.number("exclude_to_s", &s.window.exclude_to_s);
  metrics.finish();

  JsonObject start = root.object("start");
  start.vector("offset_m", 3, &s.start_offset, Range::closed(-50.0, 50.0));
  start.vector("euler_offset_rad", 3, &s.start_euler_offset, Range::closed(-1.4, 1.4));
  start.finish();

  JsonObject plant = root.object("plant");
  plant.number("mass_scale", &s.perturbation.mass_scale, Range::open(0.0, 10.0));
  plant.number("inertia_scale", &s.perturbation.inertia_scale, Range::open(0.0, 10.0));
  plant.number("K_beta", &s.perturbation.K_beta, Range::closed(0.0, 100.0));
  plant.number("s_T", &s.perturbation.s_T, Range::closed(-1.0, 1.0));
  plant.number("drag_rate", &s.drag_rate, Range::non_negative());
  plant.vector("actuator_tau_s", 4, &s.actuator_tau, Range::closed(0.0, 10.0));
  plant.number("max_tilt_rad", &s.max_tilt, Range::open(0.0, 1.5));
  plant.finish();

  JsonObject wind = root.object("wind");
  wind.number("w20_mps", &s.wind.w20_mps, Range::closed(0.0, 100.0));
  wind.number("from_direction_rad", &s.wind.from_direction_rad);
  wind.number("turbulence_scale", &s.wind.turbulence_scale, Range::closed(0.0, 10.0));
  wind.number("speed_floor_mps", &s.wind.speed_floor_mps, Range::positive());
  wind.boolean("start_stationary", &s.wind.start_stationary);
  if (wind.has("gusts")) {
    std::vector<JsonObject> gusts = wind.object_list("gusts", kMaxWindGusts);
    s.wind.num_gusts = 0;
    for (JsonObject& g : gusts) {
      DiscreteGust<double> gust;
      g.number("start_s", &gust.start_s);
      g.number("rise_s", &gust.rise_s, Range::positive());
      g.number("hold_s", &gust.hold_s, Range::non_negative());
      g.vector("amplitude_ned_mps", 3, &gust.amplitude_ned, Range::closed(-100.0, 100.0));
      int shape = 0;
      if (g.choice("shape", {"pulse", "ramp-hold"}, &shape))
        gust.shape = shape == 0 ? GustShape::kPulse : GustShape::kRampHold;
      g.finish();
      s.wind.add_gust(gust);
    }
  }
  wind.finish();

  JsonObject sensors = root.object("sensors");
  int preset = -1;
  if (sensors.choice("preset", {"ideal", "nominal"}, &preset))
    s.sensors = preset == 0 ? SensorParameters<double>::ideal() : SensorParameters<double>::nominal();
  if (sensors.has("position")) read_channel(sensors.object("position"), &s.sensors.position);
  if (sensors.has("velocity")) read_channel(sensors.object("velocity"), &s.sensors.velocity);
  if (sensors.has("euler")) read_channel(sensors.object("euler"), &s.sensors.euler);
  if (sensors.has("body_rate")) read_channel(sensors.object("body_rate"), &s.sensors.body_rate);
  sensors.finish();

  if (root.has("faults")) {
    s.faults = FaultSchedule<double>();
    for (JsonObject& o : root.object_list("faults", kMaxFaults)) {
      Fault<double> fault;
      int fault_kind = 0;
      if (!o.has("kind")) errors->add(o.path() + ".kind", "is required");
      o.choice("kind", {"sensor-dropout", "sensor-stuck", "sensor-bias-step", "sensor-noise", "sensor-delay",
                        "actuator-stuck", "thrust-loss", "actuator-lag"},
               &fault_kind);
      fault.kind = static_cast<FaultKind>(fault_kind);
      o.number("start_s", &fault.start_s);
      o.number("duration_s", &fault.duration_s, Range::positive());
      int group = 0;
      if (o.choice("group", {"position", "velocity", "euler", "body_rate"}, &group))
        fault.group = static_cast<SensorGroup>(group);
      o.integer("actuator", &fault.actuator, 0, 3);
      o.vector("value", 3, &fault.value);
      o.number("scale", &fault.scale, Range::positive());
      o.integer("ticks", &fault.ticks, 1, kMaxFaultDelayTicks);
      o.finish();
      s.faults.add(fault);
    }
  }
  root.accept("faults");
  if (root.has("controller")) f.controller = j.at("controller");
  root.accept("controller");
  root.finish();

  if (errors->empty()) {
    const ConfigError e = s.validate();
    if (!e.ok()) errors->add("", e.message());
  }
  return f;
}

/// The complete scenario as JSON (every key written, no "base"): what `heli-sim scenario` prints.
inline nlohmann::json scenario_to_json(const ScenarioFile& f) {
  using namespace scenario_json_detail;
  const Scenario<double>& s = f.scenario;
  const PaperProfile<double>& pp = s.reference.paper;
  const FigureEightProfile<double>& fe = s.reference.figure_eight;
  static const char* const kProfiles[] = {"paper", "figure-eight", "hold"};
  static const char* const kDerivs[] = {"analytic", "numerical"};
  nlohmann::json gusts = nlohmann::json::array();
  for (int i = 0; i < s.wind.num_gusts; ++i) {
    const DiscreteGust<double>& g = s.wind.gusts[static_cast<std::size_t>(i)];
    gusts.push_back({{"start_s", g.start_s},
                     {"rise_s", g.rise_s},
                     {"hold_s", g.hold_s},
                     {"amplitude_ned_mps", vec(g.amplitude_ned)},
                     {"shape", g.shape == GustShape::kPulse ? "pulse" : "ramp-hold"}});
  }
  nlohmann::json j;
  j["name"] = f.name;
  if (!f.description.empty()) j["description"] = f.description;
  j["duration_s"] = s.duration_s;
  j["control_period_s"] = s.control_period;
  j["substeps"] = s.substeps;
  j["seeds"] = s.seeds;
  j["reference"] = {
      {"profile", kProfiles[static_cast<int>(s.reference.kind)]},
      {"derivatives", kDerivs[static_cast<int>(s.reference.derivatives)]},
      {"paper",
       {{"hold_position_m", vec(pp.hold_position)},
        {"circle_start_s", pp.circle_start},
        {"circle_end_s", pp.circle_end},
        {"radius_m", pp.radius},
        {"omega_rad_s", pp.omega},
        {"circle_altitude_z_m", pp.circle_altitude_z},
        {"z_filter_omega_rad_s", pp.z_filter_omega}}},
      {"figure_eight",
       {{"start_position_m", vec(fe.start_position)},
        {"start_yaw_rad", fe.start_yaw},
        {"step_time_s", fe.step_time},
        {"step_position_m", vec(fe.step_position)},
        {"step_yaw_rad", fe.step_yaw},
        {"eight_start_s", fe.eight_start},
        {"eight_end_s", fe.eight_end},
        {"amplitude_m", fe.amplitude},
        {"omega_rad_s", fe.omega}}},
      {"hold", {{"position_m", vec(s.reference.hold.position)}, {"yaw_rad", s.reference.hold.yaw}}}};
  j["metrics"] = {{"exclude_from_s", s.window.exclude_from_s}, {"exclude_to_s", s.window.exclude_to_s}};
  j["start"] = {{"offset_m", vec(s.start_offset)}, {"euler_offset_rad", vec(s.start_euler_offset)}};
  j["plant"] = {{"mass_scale", s.perturbation.mass_scale},
                {"inertia_scale", s.perturbation.inertia_scale},
                {"K_beta", s.perturbation.K_beta},
                {"s_T", s.perturbation.s_T},
                {"drag_rate", s.drag_rate},
                {"actuator_tau_s", vec(s.actuator_tau)},
                {"max_tilt_rad", s.max_tilt}};
  j["wind"] = {{"w20_mps", s.wind.w20_mps},
               {"from_direction_rad", s.wind.from_direction_rad},
               {"turbulence_scale", s.wind.turbulence_scale},
               {"speed_floor_mps", s.wind.speed_floor_mps},
               {"start_stationary", s.wind.start_stationary},
               {"gusts", gusts}};
  j["sensors"] = {{"position", channel_json(s.sensors.position)},
                  {"velocity", channel_json(s.sensors.velocity)},
                  {"euler", channel_json(s.sensors.euler)},
                  {"body_rate", channel_json(s.sensors.body_rate)}};
  nlohmann::json faults = nlohmann::json::array();
  static const char* const kGroups[] = {"position", "velocity", "euler", "body_rate"};
  for (int i = 0; i < s.faults.count; ++i) {
    const Fault<double>& x = s.faults.faults[static_cast<std::size_t>(i)];
    nlohmann::json o = {{"kind", to_string(x.kind)}, {"start_s", x.start_s}, {"group", kGroups[static_cast<int>(x.group)]},
                        {"actuator", x.actuator}, {"value", vec(x.value)}, {"scale", x.scale}, {"ticks", x.ticks}};
    if (std::isfinite(x.duration_s)) o["duration_s"] = x.duration_s;  // absent: to the end of the run
    faults.push_back(o);
  }
  j["faults"] = faults;
  if (!f.controller.is_null()) j["controller"] = f.controller;
  return j;
}

/// Reads and checks a scenario file. On failure returns false with every error in `errors`.
inline bool load_scenario_file(const std::string& path, ScenarioFile* out, JsonErrors* errors) {
  nlohmann::json j;
  if (!load_json_file(path, &j, errors)) return false;
  *out = scenario_from_json(j, errors);
  return errors->empty();
}

}  // namespace helicontrol::tool
