#include "sim/output/output.hpp"

#include "sim/scenario/airframe_file.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace smcmpc::sim {

std::vector<std::string> csv_columns() {
  return {"t",
          "x",
          "y",
          "z",
          "phi",
          "theta",
          "psi",
          "xd",
          "yd",
          "zd",
          "phid",
          "thetad",
          "psid",
          "x_r",
          "y_r",
          "z_r",
          "xd_r",
          "yd_r",
          "zd_r",
          "psi_r",
          "u_x",
          "u_y",
          "phi_r",
          "theta_r",
          "tau_phi_cmd",
          "tau_theta_cmd",
          "tau_psi_cmd",
          "Fz_cmd",
          "tau_phi",
          "tau_theta",
          "tau_psi",
          "Fz",
          "w1",
          "w2",
          "w3",
          "w4",
          "T1",
          "T2",
          "T3",
          "T4",
          "sat_low",
          "sat_high",
          "mpc_updated",
          "qp_iter",
          "envelope_limited",
          "mixer_desaturated",
          "Fd_x",
          "Fd_y",
          "Fd_z",
          "taud_phi",
          "taud_theta",
          "taud_psi",
          "tilt_bound",
          "dhat_x",
          "dhat_y",
          "dhat_z",
          "dhat_phi",
          "dhat_theta",
          "dhat_psi",
          "status"};
}

void tick_values(const TickRecord& r, double (&v)[kLogColumns]) {
  int n = 0;
  v[n++] = r.t_s;
  for (int i = 0; i < 12; ++i) v[n++] = r.x(i);
  for (int i = 0; i < 3; ++i) v[n++] = r.ref.pos_m(i);
  for (int i = 0; i < 3; ++i) v[n++] = r.ref.vel_m_s(i);
  v[n++] = r.ref.yaw_rad;
  v[n++] = r.ctrl.u_xy(0);
  v[n++] = r.ctrl.u_xy(1);
  v[n++] = r.ctrl.phi_r;
  v[n++] = r.ctrl.theta_r;
  for (int i = 0; i < 4; ++i) v[n++] = r.ctrl.wrench_cmd(i);
  for (int i = 0; i < 4; ++i) v[n++] = r.ctrl.wrench_achieved(i);
  for (int i = 0; i < 4; ++i) v[n++] = r.ctrl.omega_rad_s(i);
  for (int i = 0; i < 4; ++i) v[n++] = r.rotor_thrust_N(i);
  v[n++] = static_cast<double>(r.ctrl.saturated_low);  // kLogFirstIntegerColumn
  v[n++] = static_cast<double>(r.ctrl.saturated_high);
  v[n++] = r.ctrl.outer_updated ? 1.0 : 0.0;
  v[n++] = static_cast<double>(r.ctrl.qp_iterations);
  v[n++] = r.ctrl.envelope_limited ? 1.0 : 0.0;
  v[n++] = r.ctrl.mixer_desaturated ? 1.0 : 0.0;
  for (int i = 0; i < 3; ++i) v[n++] = r.dist_force_N(i);
  for (int i = 0; i < 3; ++i) v[n++] = r.dist_torque_Nm(i);
  v[n++] = r.ctrl.tilt_bound_rad;
  v[n++] = r.ctrl.disturbance_m_s2(0);  // offset_free's estimate [m/s^2] (0 when off)
  v[n++] = r.ctrl.disturbance_m_s2(1);
  v[n++] = r.ctrl.disturbance_z_m_s2;  // offset_free.altitude's [m/s^2]
  for (int i = 0; i < 3; ++i) v[n++] = r.ctrl.disturbance_attitude_rad_s2(i);  // [rad/s^2]
  v[n++] = static_cast<double>(static_cast<int>(r.status));
}

CsvTickLogger::CsvTickLogger(const std::string& path, int every)
    : csv_(path), every_(every < 1 ? 1 : every) {
  csv_.header(csv_columns());
}

void CsvTickLogger::on_tick(const TickRecord& r) {
  if (r.tick % every_ != 0) return;
  double v[kLogColumns];
  tick_values(r, v);
  csv_.fields(v, kLogFirstIntegerColumn);
  for (int i = kLogFirstIntegerColumn; i < kLogFirstIntegerColumn + kLogIntegerColumns; ++i) {
    csv_.field(static_cast<long>(v[i]));
  }
  constexpr int kAfter = kLogFirstIntegerColumn + kLogIntegerColumns;
  csv_.fields(v + kAfter, kLogColumns - 1 - kAfter);
  csv_.field(to_string(r.status));
  csv_.end_row();
}

void CsvTickLogger::on_finish() { csv_.flush(); }

NpyTickLogger::NpyTickLogger(const std::string& path, int every)
    : npy_(path, csv_columns()), every_(every < 1 ? 1 : every) {}

void NpyTickLogger::on_tick(const TickRecord& r) {
  if (r.tick % every_ != 0) return;
  double v[kLogColumns];
  tick_values(r, v);
  npy_.row(v);
}

void NpyTickLogger::on_finish() { npy_.flush(); }

const char* to_string(LogFormat f) noexcept { return f == LogFormat::kNpy ? "npy" : "csv"; }

bool parse_log_format(const std::string& s, LogFormat& out) noexcept {
  if (s == "csv") {
    out = LogFormat::kCsv;
    return true;
  }
  if (s == "npy") {
    out = LogFormat::kNpy;
    return true;
  }
  return false;
}

std::unique_ptr<TickObserver> make_tick_logger(LogFormat format, const std::string& path,
                                               int every) {
  if (format == LogFormat::kNpy) return std::make_unique<NpyTickLogger>(path, every);
  return std::make_unique<CsvTickLogger>(path, every);
}

nlohmann::json summary_json(const RunInfo& info, const RunResult& r) {
  using nlohmann::json;
  json j;
  j["case"] = info.case_name;
  j["preset"] = info.preset;
  j["ok"] = r.ok;
  j["error"] = r.error;
  j["interrupted"] = r.interrupted;
  json iae = json::object();
  for (int i = 0; i < 6; ++i) iae[kIaeNames[i]] = r.iae[i];
  j["iae"] = iae;
  if (info.paper_iae) {
    json p = json::object(), rel = json::object();
    for (int i = 0; i < 6; ++i) {
      p[kIaeNames[i]] = (*info.paper_iae)[i];
      rel[kIaeNames[i]] = r.iae[i] / (*info.paper_iae)[i] - 1.0;
    }
    j["paper_iae"] = p;
    j["paper_table"] = info.paper_table;
    j["iae_relative_to_paper"] = rel;
  }
  const RunStats& s = r.stats;
  j["rotor_saturation_fraction"] = s.rotor_saturation_fraction;
  j["position_error_rms_m"] = s.position_error_rms_m;
  j["position_error_max_m"] = s.position_error_max_m;
  j["rotor_delta_mean_rad_s"] = s.rotor_delta_mean_rad_s;
  j["rotor_delta_p99_rad_s"] = s.rotor_delta_p99_rad_s;
  j["rotor_limit_fraction"] = s.rotor_limit_fraction;
  j["envelope_limited_fraction"] = s.envelope_limited_fraction;
  j["mixer_desaturated_fraction"] = s.mixer_desaturated_fraction;
  j["wall_time_s"] = s.wall_time_s;
  j["sim_time_s"] = s.sim_time_s;
  j["realtime_factor"] = s.wall_time_s > 0 ? s.sim_time_s / s.wall_time_s : 0.0;
  j["stats"] = {
      {"ticks", s.ticks},
      {"mpc_steps", s.mpc_steps},
      {"qp_iterations_mean", s.qp_iterations_mean},
      {"qp_iterations_max", s.qp_iterations_max},
      {"saturated_ticks", s.saturated_ticks},
      {"non_ok_ticks", s.non_ok_ticks},
      {"first_non_ok_status", to_string(s.first_non_ok)},
      {"first_non_ok_t_s", s.first_non_ok_t_s},
      {"worst_status", to_string(s.worst_status)},
      {"worst_status_t_s", s.worst_status_t_s},
      {"position_error_rms_m", s.position_error_rms_m},
      {"position_error_max_m", s.position_error_max_m},
      {"rotor_delta_mean_rad_s", s.rotor_delta_mean_rad_s},
      {"rotor_delta_p99_rad_s", s.rotor_delta_p99_rad_s},
      {"rotor_limit_fraction", s.rotor_limit_fraction},
      {"envelope_limited_fraction", s.envelope_limited_fraction},
      {"mixer_desaturated_fraction", s.mixer_desaturated_fraction},
      {"disturbance_final_m_s2", {s.disturbance_final_m_s2[0], s.disturbance_final_m_s2[1]}},
      {"disturbance_final_z_m_s2", s.disturbance_final_z_m_s2},
      {"disturbance_final_attitude_rad_s2",
       {s.disturbance_final_attitude_rad_s2[0], s.disturbance_final_attitude_rad_s2[1],
        s.disturbance_final_attitude_rad_s2[2]}},
      {"disturbance_frozen_fraction", s.disturbance_frozen_fraction},
      {"integrator_steps", s.integrator.steps},
      {"integrator_restarts", s.integrator.restarts},
      {"integrator_refreshes", s.integrator.refreshes},
      {"rhs_evals", s.rhs_evals},
      {"error_test_failures", s.integrator.error_test_failures},
      {"nonlinear_conv_failures", s.integrator.nonlinear_conv_failures},
  };
  if (info.profiled) {
    const long outer = s.mpc_steps, inner_only = s.ticks - s.mpc_steps;
    const double smc_per_tick =
        inner_only > 0 ? (s.controller_time_s - s.controller_outer_ticks_time_s) / inner_only : 0.0;
    j["time_breakdown_s"] = {
        {"controller", s.controller_time_s},
        {"controller_mpc_estimate", s.controller_outer_ticks_time_s - double(outer) * smc_per_tick},
        {"controller_smc_mixer_estimate", double(s.ticks) * smc_per_tick},
        {"integrator", s.integrator_time_s},
        {"logging", s.observer_time_s}};
  } else {
    j["time_breakdown_s"] = nullptr;  // not timed (smcmpc-fly --profile)
  }
  j["config"] = {{"inner_mode", to_string(info.inner_mode)},
                 {"inner_rate_hz", info.inner_rate_hz},
                 {"outer_rate_hz", info.outer_rate_hz},
                 {"duration_s", info.duration_s},
                 {"disturbance", info.disturbance},
                 {"Jr_kgm2", info.Jr_kgm2},
                 {"integrator", to_string(info.integrator.kind)},
                 {"rtol", info.integrator.rtol},
                 {"atol", info.integrator.atol},
                 {"restart_on_input_jumps", info.restart_on_input_jumps},
                 {"refresh_at_input_jumps", info.integrator.refresh_at_input_jumps},
                 {"u_min", info.u_min},
                 {"u_max", info.u_max},
                 {"rotor_thrust_max_N", info.rotor_thrust_max_N},
                 {"csv", info.csv_path},
                 {"log", info.csv_path},
                 {"log_format", to_string(info.log_format)}};
  if (info.vehicle) j["plant"] = vehicle_json(*info.vehicle);
  if (!info.mujoco_model.empty()) j["mujoco_model"] = info.mujoco_model;
  return j;
}

nlohmann::json vehicle_json(const VehicleParams& v) {
  using nlohmann::json;
  auto vec3 = [](const Vec3<double>& a) { return json::array({a(0), a(1), a(2)}); };
  const QuadParams<double>& q = v.quad;
  json j = {{"mass_kg", q.mass_kg},
            {"Ixx_kgm2", q.Ixx_kgm2},
            {"Iyy_kgm2", q.Iyy_kgm2},
            {"Izz_kgm2", q.Izz_kgm2},
            {"b_Ns2", q.b_Ns2},
            {"d_f_Nms2", q.d_f_Nms2},
            {"l_m", q.l_m},
            {"Jr_kgm2", q.Jr_kgm2},
            {"g_m_s2", q.g_m_s2},
            {"rotor_time_constant_s", v.rotor_time_constant_s},
            {"rotor_speed_max_rad_s", v.rotor_speed_max_rad_s},
            {"noise",
             {{"position_m", v.noise.position_m},
              {"velocity_m_s", v.noise.velocity_m_s},
              {"angle_rad", v.noise.angle_rad},
              {"rate_rad_s", v.noise.rate_rad_s}}},
            {"measurement_delay_ticks", v.measurement_delay_ticks},
            {"wind",
             {{"constant_m_s2", vec3(v.wind.constant_m_s2)},
              {"gust_sigma_m_s2", vec3(v.wind.gust_sigma_m_s2)},
              {"gust_time_constant_s", v.wind.gust_time_constant_s}}},
            {"seed", v.seed},
            {"rotor_layout", !v.rotor_layout                      ? "controller"
                             : *v.rotor_layout == RotorLayout::kX ? "x"
                                                                  : "plus"}};
  if (v.airframe) j["airframe"] = airframe_to_json(*v.airframe);  // the true vehicle in full
  return j;
}

void write_summary_json(const std::string& path, const RunInfo& info, const RunResult& r) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  f << summary_json(info, r).dump(2) << "\n";
  if (!f) throw std::runtime_error("write error on " + path);
}

std::string iae_table(const Iae& ours, const std::optional<Iae>& paper, const std::string& title,
                      const std::string& paper_label) {
  std::string s;
  char line[160];
  std::snprintf(line, sizeof line, "%s\n", title.c_str());
  s += line;
  if (paper) {
    std::snprintf(line, sizeof line, "  %-6s %12s %12s %9s\n", "state", "ours", paper_label.c_str(),
                  "diff");
  } else {
    std::snprintf(line, sizeof line, "  %-6s %12s\n", "state", "ours");
  }
  s += line;
  for (int i = 0; i < 6; ++i) {
    if (paper) {
      std::snprintf(line, sizeof line, "  %-6s %12.6g %12.6g %+8.1f%%\n", kIaeNames[i], ours[i],
                    (*paper)[i], 100.0 * (ours[i] / (*paper)[i] - 1.0));
    } else {
      std::snprintf(line, sizeof line, "  %-6s %12.6g\n", kIaeNames[i], ours[i]);
    }
    s += line;
  }
  return s;
}

}  // namespace smcmpc::sim
