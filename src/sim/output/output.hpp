/// @file
/// Run output: the per-tick log (CSV, or NumPy .npy; written as the run goes) and the JSON
/// summary.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sim/output/csv_writer.hpp"
#include "sim/output/npy_writer.hpp"
#include "sim/run/simulator.hpp"

namespace smcmpc::sim {

/// The CSV columns, in order: t, the 12 states, the references, u_x, u_y, phi_r, theta_r, the
/// commanded and achieved wrench, rotor speeds and thrusts, saturation bit masks, MPC update,
/// QP iterations, the envelope and mixer flags (issue 15), the disturbance force and torque, the
/// tilt bound [rad] and the status name.
std::vector<std::string> csv_columns();

/// Number of columns of a log row (csv_columns().size()).
inline constexpr int kLogColumns = 60;
/// Index of the first of the integer columns (sat_low, sat_high, mpc_updated, qp_iter,
/// envelope_limited, mixer_desaturated) and their number.
inline constexpr int kLogFirstIntegerColumn = 40;
/// Number of the integer columns.
inline constexpr int kLogIntegerColumns = 6;
/// One log row as numbers, in csv_columns() order; the last, status, as the numeric value of
/// smcmpc::Status (0 = ok).
void tick_values(const TickRecord& r, double (&out)[kLogColumns]);

/// Writes one CSV row per tick. `every` > 1 keeps every n-th tick only.
class CsvTickLogger final : public TickObserver {
 public:
  /// Opens `path` (throws std::runtime_error naming it) and writes the header.
  explicit CsvTickLogger(const std::string& path, int every = 1);
  /// Writes the row of tick `r` (every `every`-th tick).
  void on_tick(const TickRecord& r) override;
  void on_finish() override;
  /// Rows written so far.
  long rows() const noexcept { return csv_.rows(); }

 private:
  CsvWriter csv_;
  int every_;
};

/// Writes one .npy record per tick (NpyWriter): the CSV's columns under the same names, every
/// one a float64 (status as its code), so `numpy.load(path)` gives a structured array.
class NpyTickLogger final : public TickObserver {
 public:
  /// Opens `path` (throws std::runtime_error naming it) and writes the header.
  explicit NpyTickLogger(const std::string& path, int every = 1);
  /// Writes the record of tick `r` (every `every`-th tick).
  void on_tick(const TickRecord& r) override;
  void on_finish() override;
  /// Records written so far.
  long rows() const noexcept { return npy_.rows(); }

 private:
  NpyWriter npy_;
  int every_;
};

/// The tick log's file format.
enum class LogFormat { kCsv, kNpy };
const char* to_string(LogFormat f) noexcept;  ///< "csv" / "npy" (also the file extension)
/// "csv" or "npy"; false if unknown.
bool parse_log_format(const std::string& s, LogFormat& out) noexcept;
/// The logger for `format` writing to `path` (throws std::runtime_error naming the path).
std::unique_ptr<TickObserver> make_tick_logger(LogFormat format, const std::string& path,
                                               int every = 1);

/// What the summary says about the run besides the result.
struct RunInfo {
  std::string case_name;  ///< "helix" / "waypoints"
  std::string preset;     ///< "digital" / "paper" / ...
  /// Sampled or continuous inner loop.
  InnerMode inner_mode = InnerMode::kSampled;
  /// The controller's inner rate [Hz].
  double inner_rate_hz = 1000, outer_rate_hz = 100;
  /// Length of the run [s].
  double duration_s = 0;
  /// The paper's disturbance (Eq. (65)) was flown.
  bool disturbance = true;
  /// The plant's rotor inertia J_r [kg m^2].
  double Jr_kgm2 = 0;
  /// The integrator and its settings.
  IntegratorSettings integrator;
  /// SimSettings::restart_on_input_jumps.
  bool restart_on_input_jumps = false;
  bool profiled = false;         ///< SimSettings::profile: time_breakdown_s is null without it
  std::optional<Iae> paper_iae;  ///< the paper's column, for the relative differences
  /// The paper's table of that column ("Table 4" / "Table 5").
  std::string paper_table;
  double u_min = -0.2, u_max = 0.2;  ///< MPC box, Eq. (62) (for the plots' constraint lines)
  double rotor_thrust_max_N = 0;     ///< b w_max^2 = m g / 2 (ERRATA E8)
  std::string csv_path;              ///< the tick log (.csv or .npy)
  /// The tick log's format.
  LogFormat log_format = LogFormat::kCsv;
  /// The true vehicle flown (written as "plant" when set; its field names are the C++ names).
  std::optional<VehicleParams> vehicle;
  /// The MJCF file flown as the true vehicle (written as "mujoco_model" when set).
  std::string mujoco_model;
};
/// @var RunInfo::outer_rate_hz
/// The controller's outer rate [Hz].
/// @var RunInfo::u_min
/// MPC box lower bound, Eq. (62) (for the plots' constraint lines).

/// The vehicle's parameters as JSON: the QuadParams fields, rotor_time_constant_s,
/// rotor_speed_max_rad_s, noise {...}, measurement_delay_ticks, wind {constant_m_s2 [x, y, z],
/// gust_sigma_m_s2 [x, y, z], gust_time_constant_s} and seed.
nlohmann::json vehicle_json(const VehicleParams& v);

/// {"case", "preset", "iae": {x, y, z, phi, theta, psi}, "rotor_saturation_fraction", the
///  RunStats figures of tracking and rotor activity (position_error_rms_m, ..._max_m,
///  rotor_delta_mean_rad_s, rotor_delta_p99_rad_s, rotor_limit_fraction,
///  envelope_limited_fraction, mixer_desaturated_fraction), "wall_time_s", "sim_time_s", "ok",
///  "error", "stats": {...}, "config": {...}, "plant": vehicle_json() when info.vehicle, ...}
nlohmann::json summary_json(const RunInfo& info, const RunResult& r);
/// Writes summary_json() to `path` (throws std::runtime_error naming the path on failure).
void write_summary_json(const std::string& path, const RunInfo& info, const RunResult& r);

/// The IAE table as text: ours beside the paper's column and the relative difference.
std::string iae_table(const Iae& ours, const std::optional<Iae>& paper, const std::string& title,
                      const std::string& paper_label);

}  // namespace smcmpc::sim
