// The flying half of the Python module (docs/python.md), free of Python: one flight with its log
// kept as columns, a batch of flights on the tools' thread pool, the protocol's runs and the
// suite. module.cpp binds these; it releases the interpreter's lock around every call here, so
// nothing here touches a Python object.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tool/protocol.hpp"
#include "tool/run.hpp"
#include "tool/suite.hpp"

namespace helicontrol::python {

/// Which rows of a flight are kept, and which of log.csv's columns (empty: all).
struct LogOptions {
  bool keep = false;
  int decimate = 1;  ///< keep the rows whose tick is a multiple of this
  std::vector<std::string> columns;
};

/// A flight's kept rows, column by column (column c's rows are data[c * capacity, + rows)).
struct ColumnData {
  std::vector<std::string> names;
  std::vector<bool> integer;  ///< tick, status, faults, rate_limited: whole numbers in log.csv
  std::int64_t rows = 0, capacity = 0, dropped = 0;
  std::vector<double> data;
};

/// log.csv's columns for a controller (sim/flight_log.hpp, docs/simulation.md), in its order.
std::vector<std::string> log_column_names(const Controller<double>& c);

struct FlightRequest {
  const tool::ScenarioFile* file = nullptr;
  const tool::ControllerSpec* spec = nullptr;
  std::uint64_t seed = 0;
};

struct FlightResult {
  bool ok = false;
  std::string error;
  nlohmann::json summary;  ///< heli-sim run's summary.json
  std::shared_ptr<ColumnData> log;  ///< null unless kept
};

/// The columns `options` asks for, checked against the controller's; false with the reason.
bool check_log_columns(const tool::ControllerSpec& spec, const LogOptions& options, std::string* error);

/// One flight as `heli-sim run` flies it (tool/run.hpp), its rows kept as `options` says.
FlightResult fly(const tool::ScenarioFile& file, const tool::ControllerSpec& spec, std::uint64_t seed,
                 const LogOptions& options);

/// Every request on up to `threads` threads; result i depends on request i alone. `done` counts
/// the flights finished; once `cancel` is set, the flights not yet started are skipped (their
/// results say so).
std::vector<FlightResult> fly_many(const std::vector<FlightRequest>& requests, int threads, const LogOptions& options,
                                   std::atomic<int>* done, const std::atomic<bool>* cancel);

/// tool::fly_runs: the protocol's training runs, scored online.
std::vector<tool::RunScore> fly_runs(const std::vector<tool::TrainingRun>& runs, const tool::ControllerParameters& p,
                                     int threads);

/// tool::run_suite: the records of the items of shard `shard` of `count`.
bool run_suite(const std::vector<tool::ScenarioFile>& flights, const std::vector<tool::ControllerSet>& sets,
               int threads, int shard, int count, nlohmann::json* runs, std::string* error);

}  // namespace helicontrol::python
