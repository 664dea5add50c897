// Sensor suite sampled once per control tick (250 Hz): position, velocity, Euler angles and
// gyro body rates (method.md §5.3, §7; docs/environment.md, "Sensors").
//
// Per channel group g (position, velocity, euler, body_rate) and axis i, at sample k:
//   m_k     = x_k + b_i + r_k + sigma_i eta_k            (eta ~ N(0, 1), white)
//   r_{k+1} = r_k + sigma_rw,i sqrt(T) zeta_k             (bias random walk, r_0 = 0)
//   output  = m_{k - d}                                   (delay of d ticks, 0 <= d <= kMaxSensorDelayTicks)
// For euler, psi of m_k is wrapped to [-pi, pi). The delay keeps the measurement as it was taken
// (a transport delay): a delayed sensor outputs exactly what the undelayed one gave d ticks
// earlier. The ring buffer is filled with the first measurement after reset(), so during the
// first d ticks the output is that first measurement.
//
// Random numbers: each sample() draws exactly one word w from the caller's Rng (the sensors'
// stream of the run, e.g. Rng::stream(run_seed, RngStreams::kSensors)). The 12 noise normals of
// the sample come from Rng::stream(w, kNoiseStream), group by group in SensorGroup order and axis
// by axis; a group with a bias walk draws its 3 walk normals from its own Rng::stream(w, g). So
// the noise draws depend on no setting at all, and the walk draws of one group on no other
// group's settings; a group without a bias walk (every bias_walk_sigma 0) opens no walk stream.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "helicontrol/core/config_error.hpp"
#include "helicontrol/core/math.hpp"
#include "helicontrol/core/types.hpp"
#include "helicontrol/interface/measurement.hpp"
#include "helicontrol/sim/random.hpp"

namespace helicontrol {

/// The true state handed to the sensor models at one control tick. The simulator fills it from
/// the plant state; body_rate is computed there as omega = W(eta) eta_dot (method.md §2.1, §5.3).
template <typename S> struct TruthSample {
  Vec3<S> position = Vec3<S>::Zero();   ///< position of the centre of gravity, NED, m
  Vec3<S> velocity = Vec3<S>::Zero();   ///< velocity relative to the ground, NED, m/s
  Vec3<S> euler = Vec3<S>::Zero();      ///< [phi, theta, psi], ZYX Euler angles, rad
  Vec3<S> body_rate = Vec3<S>::Zero();  ///< angular velocity in body axes [p, q, r], rad/s
};

/// Sub-stream of a sample's word that gives the noise normals of every group (the walk streams
/// are the groups' own ids 0-3).
constexpr std::uint64_t kNoiseStream = 4;

/// Largest supported sensor delay, ticks (ring buffer capacity kMaxSensorDelayTicks + 1).
constexpr int kMaxSensorDelayTicks = 8;

/// Channel groups; the value is also the group's sub-stream id.
enum class SensorGroup : int { kPosition = 0, kVelocity = 1, kEuler = 2, kBodyRate = 3 };
constexpr int kNumSensorGroups = 4;

/// Error model of one channel group, in the group's unit u (m, m/s, rad or rad/s).
template <typename S> struct SensorChannelParameters {
  Vec3<S> noise_sigma = Vec3<S>::Zero();      ///< white-noise standard deviation per axis, u, >= 0
  Vec3<S> bias = Vec3<S>::Zero();             ///< constant bias per axis, u, finite
  Vec3<S> bias_walk_sigma = Vec3<S>::Zero();  ///< bias random-walk intensity per axis, u/sqrt(s), >= 0
  int delay_ticks = 0;                        ///< delay, ticks, 0..kMaxSensorDelayTicks

  ConfigError validate(const char* prefix) const {
    FieldName f(prefix);
    ConfigCheck c;
    for (int i = 0; i < 3; ++i) {
      c.non_negative(f("noise_sigma[%d]", i), noise_sigma(i));
    }
    for (int i = 0; i < 3; ++i) {
      c.finite(f("bias[%d]", i), bias(i));
    }
    for (int i = 0; i < 3; ++i) {
      c.non_negative(f("bias_walk_sigma[%d]", i), bias_walk_sigma(i));
    }
    c.in_range(f("delay_ticks"), delay_ticks, 0, kMaxSensorDelayTicks);
    return c.result();
  }
};

/// Parameters of the sensor suite.
template <typename S> struct SensorParameters {
  S sample_period_s = S(0.004);              ///< T, s, > 0 (250 Hz); scales the bias walk
  SensorChannelParameters<S> position;       ///< position, m (NED)
  SensorChannelParameters<S> velocity;       ///< velocity, m/s (NED)
  SensorChannelParameters<S> euler;          ///< [phi, theta, psi], rad
  SensorChannelParameters<S> body_rate;      ///< gyro [p, q, r], rad/s

  /// Perfect sensors: no noise, no bias, no delay.
  static SensorParameters ideal() { return SensorParameters(); }

  /// Default error levels of a small helicopter with a Pixhawk-class autopilot and an external
  /// position/velocity source (estimates, not identified values; docs/environment.md):
  /// position 0.02 m (0.03 m down), velocity 0.03 m/s, angles 0.003 rad (0.005 rad yaw) with
  /// biases [0.002, -0.002, 0] rad, gyro 0.01 rad/s with biases [0.003, -0.002, 0.001] rad/s.
  /// No bias walk, no delay.
  static SensorParameters nominal() {
    SensorParameters p;
    p.position.noise_sigma << S(0.02), S(0.02), S(0.03);
    p.velocity.noise_sigma << S(0.03), S(0.03), S(0.03);
    p.euler.noise_sigma << S(0.003), S(0.003), S(0.005);
    p.euler.bias << S(0.002), S(-0.002), S(0);
    p.body_rate.noise_sigma << S(0.01), S(0.01), S(0.01);
    p.body_rate.bias << S(0.003), S(-0.002), S(0.001);
    return p;
  }

  const SensorChannelParameters<S>& group(SensorGroup g) const {
    switch (g) {
      case SensorGroup::kPosition: return position;
      case SensorGroup::kVelocity: return velocity;
      case SensorGroup::kEuler: return euler;
      case SensorGroup::kBodyRate: break;
    }
    return body_rate;
  }

  ConfigError validate() const {
    ConfigCheck c;
    c.positive("sensors.sample_period_s", sample_period_s);
    c.merge(position.validate("sensors.position"));
    c.merge(velocity.validate("sensors.velocity"));
    c.merge(euler.validate("sensors.euler"));
    c.merge(body_rate.validate("sensors.body_rate"));
    return c.result();
  }
};

/// What went wrong in the last sample (the output is still finite).
enum class SensorStatus {
  kOk,
  kNonFiniteInput,  ///< the truth had NaN/inf: nothing advanced, the previous output returned
};

/// The sensor suite (model in the file header). Build with create(); reset() between runs.
template <typename S> class Sensors {
 public:
  static Expected<Sensors> create(const SensorParameters<S>& p) {
    const ConfigError e = p.validate();
    if (!e.ok()) return e;
    return Sensors(p);
  }

  /// One measurement of `truth` (see the file header). Draws one word from rng.
  Measurement<S> sample(const TruthSample<S>& truth, Rng& rng) noexcept {
    const std::uint64_t base = rng.next_u64();
    if (!all_finite(truth.position) || !all_finite(truth.velocity) || !all_finite(truth.euler) ||
        !all_finite(truth.body_rate)) {
      status_ = SensorStatus::kNonFiniteInput;
      return last_;
    }
    status_ = SensorStatus::kOk;
    // The noise normals of every group from one stream, the walk normals from the group's own
    // (file header).
    Rng noise_stream = Rng::stream_with_key(base, noise_key_);  // Rng::stream(base, kNoiseStream)
    double z[3 * kNumSensorGroups];
    noise_stream.normals(z, 3 * kNumSensorGroups);
    const Vec3<S>* const x[kNumSensorGroups] = {&truth.position, &truth.velocity, &truth.euler, &truth.body_rate};
    Vec3<S>* const out[kNumSensorGroups] = {&last_.position, &last_.velocity, &last_.euler, &last_.body_rate};
    for (int g = 0; g < kNumSensorGroups; ++g) {
      const double* n = z + 3 * g;
      const Vec3<S> eta(static_cast<S>(n[0]), static_cast<S>(n[1]), static_cast<S>(n[2]));
      Vec3<S> zeta = Vec3<S>::Zero();
      if (walks_[static_cast<std::size_t>(g)]) {
        Rng walk_stream = Rng::stream_with_key(base, walk_keys_[g]);  // Rng::stream(base, g)
        double w[3];
        walk_stream.normals(w, 3);
        zeta << static_cast<S>(w[0]), static_cast<S>(w[1]), static_cast<S>(w[2]);
      }
      *out[g] = channel(static_cast<SensorGroup>(g), *x[g], eta, zeta);
    }
    return last_;
  }

  /// Forgets the history: bias walks back to 0, delay buffers empty, output zero.
  void reset() noexcept {
    for (auto& st : state_) {
      st.walk.setZero();
      st.head = 0;
      st.primed = false;
      for (auto& v : st.ring) v.setZero();
    }
    last_ = Measurement<S>();
    status_ = SensorStatus::kOk;
  }

  /// Current total bias of a group (constant bias + random walk), in the group's unit.
  Vec3<S> bias(SensorGroup g) const {
    return p_.group(g).bias + state_[static_cast<std::size_t>(g)].walk;
  }
  const Measurement<S>& last() const { return last_; }
  SensorStatus status() const { return status_; }
  const SensorParameters<S>& parameters() const { return p_; }

 private:
  static constexpr int kCapacity = kMaxSensorDelayTicks + 1;

  struct ChannelState {
    std::array<Vec3<S>, kCapacity> ring;
    int head = 0;
    bool primed = false;
    Vec3<S> walk = Vec3<S>::Zero();
  };

  explicit Sensors(const SensorParameters<S>& p) : p_(p) {
    using std::sqrt;
    sqrt_period_ = sqrt(p_.sample_period_s);
    noise_key_ = Rng::stream_key(kNoiseStream);
    for (int g = 0; g < kNumSensorGroups; ++g) {
      walks_[static_cast<std::size_t>(g)] = !(p_.group(static_cast<SensorGroup>(g)).bias_walk_sigma.array() == S(0)).all();
      walk_keys_[g] = Rng::stream_key(static_cast<std::uint64_t>(g));
    }
    reset();
  }

  /// Group g's measurement of x with its noise normals eta and walk normals zeta (used only when
  /// the group has a bias walk).
  Vec3<S> channel(SensorGroup g, const Vec3<S>& x, const Vec3<S>& eta, const Vec3<S>& zeta) noexcept {
    const SensorChannelParameters<S>& cp = p_.group(g);
    ChannelState& st = state_[static_cast<std::size_t>(g)];
    Vec3<S> m = x + cp.bias + st.walk + cp.noise_sigma.cwiseProduct(eta);
    if (g == SensorGroup::kEuler) m(2) = wrap_angle(m(2));  // psi wrapped to [-pi, pi)
    if (walks_[static_cast<std::size_t>(g)]) st.walk += sqrt_period_ * cp.bias_walk_sigma.cwiseProduct(zeta);

    if (cp.delay_ticks == 0) return m;  // no delay: the ring would hand back m itself

    if (!st.primed) {
      for (auto& v : st.ring) v = m;
      st.primed = true;
      st.head = 0;
    } else {
      st.head = (st.head + 1) % kCapacity;
      st.ring[static_cast<std::size_t>(st.head)] = m;
    }
    const int idx = (st.head - cp.delay_ticks + kCapacity) % kCapacity;
    return st.ring[static_cast<std::size_t>(idx)];
  }

  SensorParameters<S> p_;
  S sqrt_period_ = S(0);                                ///< sqrt(T), for the bias walk
  std::array<bool, kNumSensorGroups> walks_{};          ///< group g has a bias walk
  std::uint64_t noise_key_ = 0;                          ///< Rng::stream_key(kNoiseStream)
  std::uint64_t walk_keys_[kNumSensorGroups] = {};       ///< Rng::stream_key(g)
  std::array<ChannelState, kNumSensorGroups> state_{};
  Measurement<S> last_;
  SensorStatus status_ = SensorStatus::kOk;
};

}  // namespace helicontrol
