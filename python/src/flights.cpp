// The flying half of the Python module: see flights.hpp.
#include "flights.hpp"

#include <algorithm>

#include "tool/parallel.hpp"

namespace helicontrol::python {
namespace {

constexpr const char* kState[16] = {"x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi",
                                    "dphi", "dtheta", "dpsi", "act_T_m", "act_T_t", "act_a1s", "act_b1s"};
constexpr const char* kMeasurement[12] = {"meas_x", "meas_y", "meas_z", "meas_vx", "meas_vy", "meas_vz",
                                          "meas_phi", "meas_theta", "meas_psi", "meas_p", "meas_q", "meas_r"};
constexpr const char* kInput[4] = {"T_m", "T_t", "a1s", "b1s"};

bool is_integer_column(const std::string& name) {
  return name == "tick" || name == "status" || name == "faults" || name == "rate_limited";
}

/// A row sink that writes the chosen columns of every `decimate`-th row into preallocated
/// columns: a row is log.csv's row as numbers (sim/flight_log.hpp's order), nothing allocated.
class ColumnSink {
 public:
  ColumnSink(ColumnData* out, std::vector<int> picked, int decimate)
      : out_(out), picked_(std::move(picked)), decimate_(decimate) {}

  void begin(const Controller<double>& /*c*/) noexcept {
    out_->rows = 0;
    out_->dropped = 0;
  }

  void record(const LogRow<double>& r) noexcept {
    if (r.tick % decimate_ != 0) return;
    if (out_->rows >= out_->capacity) {
      ++out_->dropped;
      return;
    }
    int n = 0;
    row_[n++] = static_cast<double>(r.tick);
    row_[n++] = r.time;
    for (int i = 0; i < 16; ++i) row_[n++] = r.state(i);
    const Measurement<double>& m = r.measurement;
    for (const Vec3<double>* v : {&m.position, &m.velocity, &m.euler, &m.body_rate})
      for (int i = 0; i < 3; ++i) row_[n++] = (*v)(i);
    for (int i = 0; i < 3; ++i) row_[n++] = r.reference.position(i);
    row_[n++] = r.reference.yaw;
    for (const PlantInput<double>* u : {&r.command.commanded, &r.command.saturated, &r.command.applied})
      for (int i = 0; i < 4; ++i) row_[n++] = (*u)(i);
    for (int i = 0; i < 3; ++i) row_[n++] = r.wind(i);
    row_[n++] = static_cast<double>(r.command.status);
    row_[n++] = static_cast<double>(r.faults);
    for (int i = 0; i < diagnostics_; ++i) row_[n++] = r.command.diagnostics[static_cast<std::size_t>(i)];
    row_[n++] = static_cast<double>(r.rate_limited);
    for (int i = 0; i < 4; ++i) row_[n++] = r.actuator_command(i);
    double* base = out_->data.data() + out_->rows;
    for (std::size_t c = 0; c < picked_.size(); ++c)
      base[static_cast<std::int64_t>(c) * out_->capacity] = row_[static_cast<std::size_t>(picked_[c])];
    ++out_->rows;
  }

  void set_diagnostics(int count) { diagnostics_ = count; }

 private:
  ColumnData* out_;
  std::vector<int> picked_;
  int decimate_;
  int diagnostics_ = 0;
  std::array<double, 64 + kMaxDiagnostics> row_{};
};

/// The columns' indices in log.csv's order; false with the reason for a name that is none.
bool pick_columns(const std::vector<std::string>& all, const std::vector<std::string>& wanted, const std::string& controller,
                  std::vector<int>* picked, std::string* error) {
  picked->clear();
  if (wanted.empty()) {
    for (std::size_t i = 0; i < all.size(); ++i) picked->push_back(static_cast<int>(i));
    return true;
  }
  for (const std::string& w : wanted) {
    const auto it = std::find(all.begin(), all.end(), w);
    if (it == all.end()) {
      std::string names;
      for (const std::string& a : all) names += (names.empty() ? "" : ", ") + a;
      *error = "columns: \"" + w + "\" is not a column of " + controller + "'s log (" + names + ")";
      return false;
    }
    if (std::find(picked->begin(), picked->end(), static_cast<int>(it - all.begin())) != picked->end()) {
      *error = "columns: \"" + w + "\" is named twice";
      return false;
    }
    picked->push_back(static_cast<int>(it - all.begin()));
  }
  return true;
}

/// The controller of `spec`, built once to read its log's columns; null with the reason.
std::unique_ptr<Controller<double>> probe(const tool::ControllerSpec& spec, std::string* error) {
  ConfigError e;
  std::unique_ptr<Controller<double>> c = tool::make_controller(spec.parameters, &e);
  if (!c) *error = e.message();
  return c;
}

}  // namespace

std::vector<std::string> log_column_names(const Controller<double>& c) {
  std::vector<std::string> v = {"tick", "t"};
  for (const char* s : kState) v.push_back(s);
  for (const char* s : kMeasurement) v.push_back(s);
  for (const char* s : {"ref_x", "ref_y", "ref_z", "ref_psi"}) v.push_back(s);
  for (const char* stage : {"cmd_", "sat_", "app_"})
    for (const char* s : kInput) v.push_back(std::string(stage) + s);
  for (const char* s : {"wind_n", "wind_e", "wind_d", "status", "faults"}) v.push_back(s);
  for (int i = 0; i < c.diagnostic_count() && i < kMaxDiagnostics; ++i) v.push_back(std::string("diag_") + c.diagnostic_name(i));
  v.push_back("rate_limited");
  for (const char* s : kInput) v.push_back(std::string("act_cmd_") + s);
  return v;
}

bool check_log_columns(const tool::ControllerSpec& spec, const LogOptions& options, std::string* error) {
  if (!options.keep) return true;
  const std::unique_ptr<Controller<double>> c = probe(spec, error);
  if (!c) return false;
  std::vector<int> picked;
  return pick_columns(log_column_names(*c), options.columns, c->name(), &picked, error);
}

FlightResult fly(const tool::ScenarioFile& file, const tool::ControllerSpec& spec, std::uint64_t seed,
                 const LogOptions& options) {
  FlightResult out;
  Scenario<double> scenario = file.scenario;
  scenario.seeds = {seed};
  tool::SeedResult r;
  if (options.keep) {
    const std::unique_ptr<Controller<double>> c = probe(spec, &out.error);
    if (!c) return out;
    const std::vector<std::string> all = log_column_names(*c);
    std::vector<int> picked;
    if (!pick_columns(all, options.columns, c->name(), &picked, &out.error)) return out;
    auto log = std::make_shared<ColumnData>();
    for (int i : picked) {
      log->names.push_back(all[static_cast<std::size_t>(i)]);
      log->integer.push_back(is_integer_column(log->names.back()));
    }
    log->capacity = (scenario.ticks() + options.decimate - 1) / options.decimate;
    log->data.assign(static_cast<std::size_t>(log->capacity) * picked.size(), 0.0);
    ColumnSink sink(log.get(), picked, options.decimate);
    sink.set_diagnostics(std::min(c->diagnostic_count(), kMaxDiagnostics));
    r = tool::fly_seed(scenario, seed, spec.parameters, sink);
    out.log = std::move(log);
  } else {
    NoRows<double> none;
    r = tool::fly_seed(scenario, seed, spec.parameters, none);
  }
  if (!r.ok) {
    out.error = r.error;
    out.log.reset();
    return out;
  }
  out.ok = true;
  out.summary = tool::run_summary_json(file, spec, r);
  return out;
}

std::vector<FlightResult> fly_many(const std::vector<FlightRequest>& requests, int threads, const LogOptions& options,
                                   std::atomic<int>* done, const std::atomic<bool>* cancel) {
  std::vector<FlightResult> out(requests.size());
  tool::parallel_for(static_cast<int>(requests.size()), threads, [&](int i) {
    FlightResult& r = out[static_cast<std::size_t>(i)];
    if (cancel && cancel->load()) {
      r.error = "cancelled";
      return;
    }
    const FlightRequest& q = requests[static_cast<std::size_t>(i)];
    r = fly(*q.file, *q.spec, q.seed, options);
    if (done) done->fetch_add(1);
  });
  return out;
}

std::vector<tool::RunScore> fly_runs(const std::vector<tool::TrainingRun>& runs, const tool::ControllerParameters& p,
                                     int threads) {
  return tool::fly_runs(runs, p, threads);
}

bool run_suite(const std::vector<tool::ScenarioFile>& flights, const std::vector<tool::ControllerSet>& sets,
               int threads, int shard, int count, nlohmann::json* runs, std::string* error) {
  return tool::run_suite(flights, sets, threads, shard, count, runs, error);
}

}  // namespace helicontrol::python
