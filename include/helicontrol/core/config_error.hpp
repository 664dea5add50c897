// Construction-time parameter validation without heap, exceptions or I/O.
//
// Error tiers (docs/conventions.md):
//  1. user configuration: `validate()` returns a ConfigError whose message names the field, the
//     value and the rule it breaks; objects are built through `create()` returning Expected<T>;
//  2. run-time trouble inside a step (bad measurement, state outside the model's domain): a status
//     enum returned by the step, never an exception;
//  3. programming errors: `assert` in debug builds.
//
// ConfigError keeps its message in a fixed buffer, so validation itself is allocation-free and
// usable with -fno-exceptions. Host code (tools, tests) may call `Expected::value_or_throw()`.
#pragma once

#include <cmath>
#include <cstdio>
#include <optional>
#include <utility>

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS)
#include <stdexcept>
#define HELICONTROL_HAS_EXCEPTIONS 1
#else
#define HELICONTROL_HAS_EXCEPTIONS 0
#endif

namespace helicontrol {

/// The first configuration rule that a parameter set breaks, or "ok".
class ConfigError {
 public:
  static constexpr int kCapacity = 224;

  /// An "ok" value: no rule is broken.
  ConfigError() { message_[0] = '\0'; }

  /// `field = value: rule`, e.g. `model.m = -1: must be > 0`.
  static ConfigError make(const char* field, double value, const char* rule) {
    ConfigError e;
    e.failed_ = true;
    // A message longer than kCapacity - 1 is cut there (snprintf terminates it); an encoding
    // error leaves it empty.
    if (std::snprintf(e.message_, kCapacity, "%s = %.9g: %s", field, value, rule) < 0) e.message_[0] = '\0';
    return e;
  }
  /// A message with free text, for rules that relate several fields.
  static ConfigError make_text(const char* text) {
    ConfigError e;
    e.failed_ = true;
    if (std::snprintf(e.message_, kCapacity, "%s", text) < 0) e.message_[0] = '\0';
    return e;
  }

  bool ok() const { return !failed_; }
  const char* message() const { return failed_ ? message_ : "ok"; }

 private:
  bool failed_ = false;
  char message_[kCapacity];
};

/// Collects the first broken rule; later checks are skipped once one failed.
///
///   ConfigCheck c;
///   c.positive("model.m", m);
///   c.in_range("model.s_T", s_T, -1, 1);
///   return c.result();
class ConfigCheck {
 public:
  template <typename S> ConfigCheck& finite(const char* field, S v) {
    if (error_.ok() && !std::isfinite(static_cast<double>(v)))
      error_ = ConfigError::make(field, static_cast<double>(v), "must be finite");
    return *this;
  }
  template <typename S> ConfigCheck& positive(const char* field, S v) {
    finite(field, v);
    if (error_.ok() && !(v > S(0))) error_ = ConfigError::make(field, static_cast<double>(v), "must be > 0");
    return *this;
  }
  template <typename S> ConfigCheck& non_negative(const char* field, S v) {
    finite(field, v);
    if (error_.ok() && !(v >= S(0)))
      error_ = ConfigError::make(field, static_cast<double>(v), "must be >= 0");
    return *this;
  }
  /// lo <= v <= hi.
  template <typename S> ConfigCheck& in_range(const char* field, S v, double lo, double hi) {
    finite(field, v);
    if (error_.ok() && !(static_cast<double>(v) >= lo && static_cast<double>(v) <= hi)) {
      char rule[96];
      std::snprintf(rule, sizeof rule, "must lie in [%.9g, %.9g]", lo, hi);
      error_ = ConfigError::make(field, static_cast<double>(v), rule);
    }
    return *this;
  }
  /// lo < v < hi.
  template <typename S> ConfigCheck& in_open_range(const char* field, S v, double lo, double hi) {
    finite(field, v);
    if (error_.ok() && !(static_cast<double>(v) > lo && static_cast<double>(v) < hi)) {
      char rule[96];
      std::snprintf(rule, sizeof rule, "must lie in (%.9g, %.9g)", lo, hi);
      error_ = ConfigError::make(field, static_cast<double>(v), rule);
    }
    return *this;
  }
  /// Any rule stated by the caller; `holds` false records it.
  ConfigCheck& rule(bool holds, const char* field, double value, const char* rule_text) {
    if (error_.ok() && !holds) error_ = ConfigError::make(field, value, rule_text);
    return *this;
  }
  ConfigCheck& merge(const ConfigError& e) {
    if (error_.ok() && !e.ok()) error_ = e;
    return *this;
  }
  const ConfigError& result() const { return error_; }

 private:
  ConfigError error_;
};

/// Field names under a prefix for ConfigCheck, "<prefix>.<key>", the key a printf format with its
/// arguments: `FieldName f("reference.waypoints"); c.non_negative(f("points[%zu].hold_s", i), h);`.
/// One buffer, reused by each call: ConfigCheck copies a name into its message when a rule breaks.
class FieldName {
 public:
  explicit FieldName(const char* prefix) : prefix_(prefix) {}
  template <typename... A> const char* operator()(const char* key, A... args) {
    const int n = std::snprintf(buf_, sizeof buf_, "%s.", prefix_);
    if (n < 0 || n >= kSize) return buf_;
    const std::size_t room = static_cast<std::size_t>(kSize - n);
    if constexpr (sizeof...(A) == 0) {
      if (std::snprintf(buf_ + n, room, "%s", key) < 0) buf_[n] = '\0';
    } else {
      if (std::snprintf(buf_ + n, room, key, args...) < 0) buf_[n] = '\0';
    }
    return buf_;
  }

 private:
  static constexpr int kSize = 128;
  const char* prefix_;
  char buf_[kSize];
};

/// A value or the ConfigError that prevented building it (a tiny C++17 stand-in for
/// std::expected; no heap).
template <typename T> class Expected {
 public:
  Expected(T value) : value_(std::move(value)) {}            // NOLINT: implicit by design
  Expected(const ConfigError& error) : error_(error) {}     // NOLINT: implicit by design

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const ConfigError& error() const { return error_; }
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }

#if HELICONTROL_HAS_EXCEPTIONS
  /// Host-side convenience: the value, or std::invalid_argument carrying the message.
  T value_or_throw() && {
    if (!ok()) throw std::invalid_argument(error_.message());
    return std::move(*value_);
  }
#endif

 private:
  std::optional<T> value_;
  ConfigError error_;
};

}  // namespace helicontrol
