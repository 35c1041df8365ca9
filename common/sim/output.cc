#include "common/sim/output.h"

#include <cstdio>
#include <nlohmann/json.hpp>

namespace alongside::sim {

const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> kColumns = {"t_s",
                                                    "leader_n_m",
                                                    "leader_e_m",
                                                    "leader_psi_rad",
                                                    "leader_u_m_s",
                                                    "leader_v_m_s",
                                                    "leader_r_rad_s",
                                                    "follower_n_m",
                                                    "follower_e_m",
                                                    "follower_psi_rad",
                                                    "follower_u_m_s",
                                                    "follower_v_m_s",
                                                    "follower_r_rad_s",
                                                    "ref_n_m",
                                                    "ref_e_m",
                                                    "ref_psi_rad",
                                                    "ref_n_dot_m_s",
                                                    "ref_e_dot_m_s",
                                                    "ref_psi_dot_rad_s",
                                                    "err_n_m",
                                                    "err_e_m",
                                                    "err_psi_rad",
                                                    "err_n_dot_m_s",
                                                    "err_e_dot_m_s",
                                                    "err_psi_dot_rad_s",
                                                    "position_error_m",
                                                    "heading_error_rad",
                                                    "velocity_error_m_s",
                                                    "xr_hat_dot_n_m_s",
                                                    "xr_hat_dot_e_m_s",
                                                    "xr_hat_dot_psi_rad_s",
                                                    "xr_hat_ddot_n_m_s2",
                                                    "xr_hat_ddot_e_m_s2",
                                                    "xr_hat_ddot_psi_rad_s2",
                                                    "xr_dot_est_err_n_m_s",
                                                    "xr_dot_est_err_e_m_s",
                                                    "xr_dot_est_err_psi_rad_s",
                                                    "e_hat_n_m",
                                                    "e_hat_e_m",
                                                    "e_hat_psi_rad",
                                                    "e_tilde_n_m",
                                                    "e_tilde_e_m",
                                                    "e_tilde_psi_rad",
                                                    "s_hat_n_m_s",
                                                    "s_hat_e_m_s",
                                                    "s_hat_psi_rad_s",
                                                    "x_hat_n_m",
                                                    "x_hat_e_m",
                                                    "x_hat_psi_rad",
                                                    "x_hat_dot_n_m_s",
                                                    "x_hat_dot_e_m_s",
                                                    "x_hat_dot_psi_rad_s",
                                                    "tau_cmd_x_n",
                                                    "tau_cmd_y_n",
                                                    "tau_cmd_n_nm",
                                                    "tau_x_n",
                                                    "tau_y_n",
                                                    "tau_n_nm",
                                                    "saturated",
                                                    "leader_fresh"};
  return kColumns;
}

CsvWriter::CsvWriter(std::ostream& out) : out_(out) {
  const auto& cols = csv_columns();
  for (size_t i = 0; i < cols.size(); ++i) out_ << (i ? "," : "") << cols[i];
  out_ << '\n';
}

void CsvWriter::write(const Sample& s) {
  char buf[64];
  bool first = true;
  const auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, first ? "%.10g" : ",%.10g", v);
    first = false;
    out_ << buf;
  };
  const auto put3 = [&](const Eigen::Vector3d& v) {
    put(v.x());
    put(v.y());
    put(v.z());
  };
  const control::CoordinationEstimates& e = s.estimates;
  put(s.t_s);
  put3(s.leader.eta_n);
  put3(s.leader.nu_b);
  put3(s.follower.eta_n);
  put3(s.follower.nu_b);
  put3(s.x_r_n);
  put3(s.x_dot_r_n);
  put3(s.follower.eta_n - s.x_r_n);
  put3(s.follower_eta_dot_n - s.x_dot_r_n);
  put(s.position_error_m);
  put(s.heading_error_rad);
  put(s.velocity_error_m_s);
  put3(e.x_dot_r_hat_n);
  put3(e.x_ddot_r_hat_n);
  put3(e.x_dot_r_hat_n - s.x_dot_r_n);
  put3(e.e_hat_n);
  put3(e.e_tilde_n);
  put3(e.s_hat_n);
  put3(e.x_hat_n);
  put3(e.x_dot_hat_n);
  put3(s.tau_b_commanded);
  put3(s.tau_b_applied);
  put(s.saturated ? 1.0 : 0.0);
  put(e.leader_fresh ? 1.0 : 0.0);
  out_ << '\n';
}

std::string summary_json(const Summary& s) {
  nlohmann::ordered_json j;
  j["scenario"] = s.scenario;
  j["scheme"] = s.scheme;
  j["feedback"] = s.feedback;
  j["duration_s"] = s.duration_s;
  j["finite"] = s.finite;
  j["settling_time_s"] = s.settling_time_s ? nlohmann::ordered_json(*s.settling_time_s)
                                           : nlohmann::ordered_json(nullptr);
  j["steady_state"] = {{"from_s", s.steady_from_s},
                       {"max_position_error_m", s.max_position_error_m},
                       {"rms_position_error_m", s.rms_position_error_m},
                       {"max_heading_error_rad", s.max_heading_error_rad},
                       {"max_velocity_error_m_s", s.max_velocity_error_m_s}};
  j["max_abs_tau_b"] = {s.max_abs_tau_b.x(), s.max_abs_tau_b.y(), s.max_abs_tau_b.z()};
  j["saturated_fraction"] = s.saturated_fraction;
  if (s.link) {
    j["link"] = {{"reports_sent", s.link->sent},
                 {"reports_lost", s.link->lost},
                 {"reports_blacked_out", s.link->blacked_out},
                 {"reports_out_of_order", s.link->out_of_order},
                 {"reports_accepted", s.link->accepted}};
  }
  return j.dump(2);
}

}  // namespace alongside::sim
