// alongside-follower --rerun: the control step re-run on a recorded voyage (rerun.h says how
// the inputs are fed and what cannot be reproduced).
#include "services/follower/rerun.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace alongside::follower {
namespace {

/// Samples of one stream fed in log order up to a bound on their source time; a sample beyond
/// the bound is held (it reached the follower late) and fed once a bound passes it. Only
/// samples logged up to kLookaheadNs after the step are looked at.
template <typename T>
class Feeder {
 public:
  /// Scenario ns past a step's time within which a sample's log time may lie for it to be fed
  /// at that step (the recorder may get a sample a little later than the follower).
  static constexpr std::int64_t kLookaheadNs = 2'000'000'000;
  /// Held samples logged this long before the step are given up (counted never_fed).
  static constexpr std::int64_t kGiveUpNs = 60'000'000'000;

  explicit Feeder(std::vector<const record::Stamped<T>*> samples) : samples_(std::move(samples)) {}

  /// Feeds (fn) every sample with time_of(sample) <= bound logged up to now + kLookaheadNs, in
  /// log order (held ones first: they were logged earlier), while more() holds; the others are
  /// held for a later step.
  /// @param logged_by only samples logged up to this (a step with no recorded command: what
  ///        had arrived by its time).
  template <typename TimeOf, typename Fn, typename More>
  void feed(std::int64_t bound, std::int64_t now, std::int64_t logged_by, TimeOf time_of, Fn fn,
            More more) {
    std::vector<std::size_t> still;
    for (const std::size_t i : held_) {
      if (time_of(*samples_[i]) <= bound && samples_[i]->log_time_ns <= logged_by && more()) {
        fn(*samples_[i]);
      } else if (samples_[i]->log_time_ns < now - kGiveUpNs) {
        ++never_fed_;
      } else {
        still.push_back(i);
      }
    }
    held_.swap(still);
    while (next_ < samples_.size() && samples_[next_]->log_time_ns <= now + kLookaheadNs) {
      if (time_of(*samples_[next_]) <= bound && samples_[next_]->log_time_ns <= logged_by &&
          more()) {
        fn(*samples_[next_]);
      } else {
        held_.push_back(next_);
      }
      ++next_;
    }
  }
  /// Feeds samples logged up to `now` in log order while more() (the setpoints' count).
  template <typename More, typename Fn>
  void feed_count(std::int64_t now, More more, Fn fn) {
    while (next_ < samples_.size() && samples_[next_]->log_time_ns <= now && more()) {
      fn(*samples_[next_]);
      ++next_;
    }
  }
  /// Samples logged by `now` but never fed (held past the bounds of every step up to it).
  std::size_t never_fed(std::int64_t now) const {
    std::size_t n = never_fed_;
    for (const std::size_t i : held_) n += samples_[i]->log_time_ns <= now ? 1 : 0;
    return n;
  }

 private:
  std::vector<const record::Stamped<T>*> samples_;
  std::vector<std::size_t> held_;
  std::size_t next_ = 0;
  std::size_t never_fed_ = 0;
};

/// Commands of one follower instance, sequence numbers growing.
struct Run {
  std::uint32_t follower_id = 0;
  std::vector<const record::Stamped<ais::ThrustCommand>*> commands;
};

struct Sums {
  double x = 0.0, y = 0.0, z = 0.0;
};

std::string mode_text(ais::CoordinationMode m) { return std::string(mode_name(m)); }

/// The samples of `all` logged after from_log_ns that `keep` accepts.
template <typename T, typename Keep>
std::vector<const record::Stamped<T>*> select(const std::vector<record::Stamped<T>>& all,
                                              std::int64_t from_log_ns, Keep keep) {
  std::vector<const record::Stamped<T>*> out;
  for (const record::Stamped<T>& s : all) {
    if (s.log_time_ns > from_log_ns && keep(s.sample)) out.push_back(&s);
  }
  return out;
}

void rerun_one(const record::Voyage& voyage, const FollowerConfig& base,
               const ais::LocalNedFrame& frame, const Run& run, bool first_run, double tol,
               RerunResult& r, Sums& sq) {
  const std::int64_t period = base.period_ns;
  const std::string who = fmt::format("run follower_id={}", run.follower_id);
  const ais::ThrustCommand& c0 = run.commands.front()->sample;
  const std::int64_t epoch =
      c0.source_time_ns - static_cast<std::int64_t>(c0.sequence_number) * period;
  for (const auto* c : run.commands) {
    const std::int64_t e =
        c->sample.source_time_ns - static_cast<std::int64_t>(c->sample.sequence_number) * period;
    if (e != epoch) {
      r.notes.push_back(fmt::format(
          "{}: not re-run: ThrustCommand sequence_number={} at source_time_ns={} is not epoch {} "
          "+ k period_ns {} (the recorded run's control rate differs from --rate-hz / the "
          "scenario's)",
          who, c->sample.sequence_number, c->sample.source_time_ns, epoch, period));
      return;
    }
  }
  FollowerConfig config = base;
  config.follower_id = run.follower_id;
  Coordinator coord(config, frame);

  // The run's statuses: its first step (sequence 0) and the recorded modes.
  // The run's first step is its latest status of sequence 0 not after its first command.
  std::optional<record::Stamped<ais::CoordinationStatus>> status0;
  const auto ours = [&](const ais::CoordinationStatus& s) {
    return s.vessel_mmsi == config.ids.vessel_mmsi && s.follower_id == run.follower_id;
  };
  for (const auto& s : voyage.coordination_statuses) {
    if (ours(s.sample) && s.sample.sequence_number == 0 &&
        s.sample.source_time_ns <= c0.source_time_ns &&
        (!status0 || s.sample.source_time_ns > status0->sample.source_time_ns)) {
      status0 = s;
    }
  }
  const std::int64_t status_from = status0 ? status0->sample.source_time_ns : c0.source_time_ns;
  std::unordered_map<std::int64_t, ais::CoordinationMode> recorded_mode;
  for (const auto& s : voyage.coordination_statuses) {
    if (ours(s.sample) && s.sample.source_time_ns >= status_from &&
        s.sample.source_time_ns <= run.commands.back()->sample.source_time_ns) {
      recorded_mode.emplace(s.sample.source_time_ns, s.sample.mode);
    }
  }
  std::int64_t k0 = static_cast<std::int64_t>(c0.sequence_number);
  std::int64_t from_log_ns = std::numeric_limits<std::int64_t>::min();
  if (status0 && (status0->sample.source_time_ns - epoch) % period == 0 &&
      status0->sample.source_time_ns - epoch >= 0 &&
      (status0->sample.source_time_ns - epoch) / period <= k0) {
    k0 = (status0->sample.source_time_ns - epoch) / period;
    // The live loop joined a running fleet when its clock at start, in ((k0-1) p, k0 p], was
    // past kJoinLateAfterNs: certain unless kJoinLateAfterNs lies inside that period.
    if (k0 * period > kJoinLateAfterNs) {
      coord.join_running_fleet();
      if ((k0 - 1) * period < kJoinLateAfterNs) {
        r.notes.push_back(fmt::format(
            "{}: first step k0={} is within one period of the join-late limit: assumed it "
            "joined a running fleet",
            who, k0));
      }
    }
    // The instance heard what came once its readers were up, just before its first step: the
    // samples logged after the step before it (its clock at start was in ((k0-1) p, k0 p]).
    from_log_ns = status0->sample.source_time_ns - period;
  } else {
    r.notes.push_back(fmt::format(
        "{}: its first CoordinationStatus (sequence_number 0) is not in the log: re-run from its "
        "first recorded command (sequence_number {}); the live state before is unknown, so the "
        "start may differ",
        who, c0.sequence_number));
    if (!first_run) from_log_ns = run.commands.front()->log_time_ns - kJoinLateAfterNs;
  }

  const std::uint32_t leader = config.ids.leader_mmsi, vessel = config.ids.vessel_mmsi;
  Feeder<ais::PositionReport> reports(
      select(voyage.position_reports, from_log_ns,
             [leader](const ais::PositionReport& p) { return p.mmsi == leader; }));
  Feeder<ais::OwnShipState> owns(
      select(voyage.own_ship_states, from_log_ns,
             [vessel](const ais::OwnShipState& s) { return s.position.mmsi == vessel; }));
  Feeder<ais::StationSetpoint> setpoints(select(voyage.station_setpoints, from_log_ns,
                                                [](const ais::StationSetpoint&) { return true; }));
  const auto report_time = [](const record::Stamped<ais::PositionReport>& s) {
    return s.sample.source_time_ns;
  };
  const auto own_time = [](const record::Stamped<ais::OwnShipState>& s) {
    return s.sample.position.source_time_ns;
  };
  const auto feed_report = [&coord](const record::Stamped<ais::PositionReport>& s) {
    coord.on_report(s.sample, s.log_time_ns);
  };
  const auto feed_own = [&coord](const record::Stamped<ais::OwnShipState>& s) {
    coord.on_own_state(s.sample, s.log_time_ns);
  };
  const auto feed_setpoint = [&coord](const record::Stamped<ais::StationSetpoint>& s) {
    coord.on_setpoint(s.sample, s.log_time_ns);
  };

  // Before its first recorded command the live instance stepped without commanding: it had not
  // yet heard enough. What it had heard by its first step is in that step's status (sequence
  // 0: reports and own states accepted); the re-run gets no more than that until the first
  // recorded command's own bounds apply. Without the cap a report or own state that the
  // recorder had logged but the live instance's readers had not yet delivered would let the
  // re-run command (and start its estimator) a step early, and every later step would differ.
  const std::uint64_t reports_cap =
      status0 ? status0->sample.reports_received : std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t owns_cap =
      status0 ? status0->sample.own_states_received : std::numeric_limits<std::uint64_t>::max();
  const std::int64_t first_recorded = static_cast<std::int64_t>(c0.sequence_number);

  std::size_t next = 0;  // the next recorded command
  bool noted_extra = false, noted_missing = false, noted_mode = false, noted_setpoints = false;
  const std::int64_t k_last =
      static_cast<std::int64_t>(run.commands.back()->sample.sequence_number);
  for (std::int64_t k = k0; k <= k_last; ++k) {
    while (next < run.commands.size() &&
           static_cast<std::int64_t>(run.commands[next]->sample.sequence_number) < k) {
      r.notes.push_back(fmt::format("{}: duplicate ThrustCommand sequence_number={} ignored", who,
                                    run.commands[next]->sample.sequence_number));
      ++next;
    }
    const std::int64_t now = epoch + k * period;
    const ais::ThrustCommand& bound = run.commands[next]->sample;
    const bool recorded = static_cast<std::int64_t>(bound.sequence_number) == k;
    // A recorded step: exactly what its command says it had; a step between: what had been
    // logged by its time, but no more than the next recorded step had.
    const std::int64_t report_bound = bound.leader_report_time_ns;
    const std::int64_t own_bound = bound.own_state_time_ns;
    const std::int64_t logged_by = recorded ? std::numeric_limits<std::int64_t>::max() : now;
    const bool before_first = k < first_recorded;
    reports.feed(report_bound, now, logged_by, report_time, feed_report, [&] {
      return !before_first || coord.gate().leader_counts().accepted < reports_cap;
    });
    owns.feed(own_bound, now, logged_by, own_time, feed_own,
              [&] { return !before_first || coord.gate().own_counts().accepted < owns_cap; });
    const std::int64_t setpoint_by = recorded ? std::numeric_limits<std::int64_t>::max() : now;
    setpoints.feed_count(
        setpoint_by, [&] { return coord.setpoints_taken() < bound.setpoints_taken; },
        feed_setpoint);
    if (recorded && coord.setpoints_taken() < bound.setpoints_taken && !noted_setpoints) {
      noted_setpoints = true;
      r.notes.push_back(fmt::format(
          "{}: sequence_number={} had taken {} setpoints, the log has {} of them (the recorder "
          "missed some, or the recording began after the follower)",
          who, k, bound.setpoints_taken, coord.setpoints_taken()));
    }

    const StepOutput out = coord.step(k, now, LinkEvents{});
    ++r.steps;
    if (out.failure) {
      r.notes.push_back(fmt::format("{}: the re-run's scheme failed at sequence_number={}: {} {}",
                                    who, k, out.failure->reason, out.failure->detail));
      r.missing_in_rerun += run.commands.size() - next;
      break;
    }
    if (const auto it = recorded_mode.find(now); it != recorded_mode.end()) {
      ++r.statuses_compared;
      if (it->second != coord.mode()) {
        ++r.mode_mismatches;
        if (!noted_mode) {
          noted_mode = true;
          r.notes.push_back(fmt::format(
              "{}: first mode difference at sequence_number={} t_s={:.3f}: recorded {}, re-run {}"
              " (QoS link events, deadline missed / liveliness lost, are not in the log)",
              who, k, out.t_s, mode_text(it->second), mode_text(coord.mode())));
        }
      }
    }
    if (!recorded) {
      if (out.command) {
        ++r.extra_in_rerun;
        if (!noted_extra) {
          noted_extra = true;
          r.notes.push_back(
              fmt::format("{}: first step the re-run commanded with no command in the log: "
                          "sequence_number={} t_s={:.3f} (or the recorder lost it)",
                          who, k, out.t_s));
        }
      }
      continue;
    }
    ++next;
    if (!out.command) {
      ++r.missing_in_rerun;
      if (!noted_missing) {
        noted_missing = true;
        r.notes.push_back(
            fmt::format("{}: first recorded command the re-run did not command: sequence_number={} "
                        "t_s={:.3f} mode={}",
                        who, k, out.t_s, mode_text(coord.mode())));
      }
      continue;
    }
    ++r.compared;
    const ais::ThrustCommand& a = *out.command;
    const double dx = a.force_x_n - bound.force_x_n, dy = a.force_y_n - bound.force_y_n,
                 dz = a.moment_z_nm - bound.moment_z_nm;
    r.max_abs_diff_x_n = std::max(r.max_abs_diff_x_n, std::abs(dx));
    r.max_abs_diff_y_n = std::max(r.max_abs_diff_y_n, std::abs(dy));
    r.max_abs_diff_z_nm = std::max(r.max_abs_diff_z_nm, std::abs(dz));
    sq.x += dx * dx;
    sq.y += dy * dy;
    sq.z += dz * dz;
    if (!within_tolerance(a.force_x_n, bound.force_x_n, tol) ||
        !within_tolerance(a.force_y_n, bound.force_y_n, tol) ||
        !within_tolerance(a.moment_z_nm, bound.moment_z_nm, tol)) {
      ++r.diverged;
      if (!r.first_divergence_sequence) r.first_divergence_sequence = bound.sequence_number;
      if (r.divergences.size() < kMaxListedDivergences) {
        r.divergences.push_back(RerunDivergence{
            run.follower_id, bound.sequence_number, bound.source_time_ns, bound.force_x_n,
            bound.force_y_n, bound.moment_z_nm, a.force_x_n, a.force_y_n, a.moment_z_nm});
      }
    }
  }
  r.setpoints_applied += coord.setpoints_applied();
  r.setpoints_refused += coord.setpoints_refused();
  if (const std::size_t n = reports.never_fed(epoch + k_last * period); n > 0) {
    r.notes.push_back(fmt::format(
        "{}: {} leader reports logged in the run were never fed (source time beyond every later "
        "command's leader_report_time_ns: dropped live, e.g. stamped in the future, or logged "
        "out of order)",
        who, n));
  }
}

}  // namespace

bool within_tolerance(double rerun, double recorded, double tolerance_n) {
  const double d = std::abs(rerun - recorded);
  return d <= tolerance_n * std::max(1.0, std::abs(recorded));  // NaN: false
}

RerunResult rerun(const record::Voyage& voyage, const FollowerConfig& config, double tolerance_n) {
  RerunResult r;
  r.tolerance_n = tolerance_n;
  const ais::LocalNedFrame frame(config.origin);
  // Runs: one per follower_id in order of appearance; a sequence number that does not grow
  // starts another run of that id.
  std::vector<Run> runs;
  std::map<std::uint32_t, std::size_t> current;  // follower_id -> its open run
  std::size_t other_vessels = 0;
  for (const auto& c : voyage.thrust_commands) {
    if (c.sample.vessel_mmsi != config.ids.vessel_mmsi) {
      ++other_vessels;
      continue;
    }
    const auto it = current.find(c.sample.follower_id);
    if (it == current.end() ||
        runs[it->second].commands.back()->sample.sequence_number >= c.sample.sequence_number) {
      if (it != current.end() &&
          runs[it->second].commands.back()->sample.sequence_number == c.sample.sequence_number) {
        r.notes.push_back(
            fmt::format("follower_id={}: duplicate ThrustCommand sequence_number={} ignored",
                        c.sample.follower_id, c.sample.sequence_number));
        continue;
      }
      current[c.sample.follower_id] = runs.size();
      runs.push_back(Run{c.sample.follower_id, {}});
    }
    runs[current[c.sample.follower_id]].commands.push_back(&c);
  }
  if (runs.empty()) {
    r.notes.push_back(fmt::format(
        "no ThrustCommand of vessel_mmsi={} in the log ({} of other vessels): nothing to re-run",
        config.ids.vessel_mmsi, other_vessels));
    return r;
  }
  Sums sq;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    rerun_one(voyage, config, frame, runs[i], i == 0, tolerance_n, r, sq);
    ++r.runs;
  }
  if (r.compared > 0) {
    const double n = static_cast<double>(r.compared);
    r.rms_diff_x_n = std::sqrt(sq.x / n);
    r.rms_diff_y_n = std::sqrt(sq.y / n);
    r.rms_diff_z_nm = std::sqrt(sq.z / n);
  }
  return r;
}

std::string rerun_table(const RerunResult& r) {
  std::string s;
  s += fmt::format(
      "re-run: {} run(s), {} steps; commands compared {}, missing in re-run {}, "
      "extra in re-run {}\n",
      r.runs, r.steps, r.compared, r.missing_in_rerun, r.extra_in_rerun);
  s += fmt::format("{:<10} {:>16} {:>16}\n", "axis", "max |diff|", "rms diff");
  s += fmt::format("{:<10} {:>16.9g} {:>16.9g}\n", "X [N]", r.max_abs_diff_x_n, r.rms_diff_x_n);
  s += fmt::format("{:<10} {:>16.9g} {:>16.9g}\n", "Y [N]", r.max_abs_diff_y_n, r.rms_diff_y_n);
  s += fmt::format("{:<10} {:>16.9g} {:>16.9g}\n", "N [N m]", r.max_abs_diff_z_nm, r.rms_diff_z_nm);
  s += fmt::format("beyond tolerance {} (|diff| <= {} max(1, |recorded|)): {}", r.tolerance_n,
                   r.tolerance_n, r.diverged);
  if (r.first_divergence_sequence) {
    s += fmt::format(", first at sequence_number={}", *r.first_divergence_sequence);
  }
  s += "\n";
  for (const RerunDivergence& d : r.divergences) {
    s += fmt::format(
        "  sequence_number={} recorded=[{:.9g}, {:.9g}, {:.9g}] rerun=[{:.9g}, {:.9g}, {:.9g}]\n",
        d.sequence_number, d.recorded_x_n, d.recorded_y_n, d.recorded_z_nm, d.rerun_x_n,
        d.rerun_y_n, d.rerun_z_nm);
  }
  s +=
      fmt::format("modes: {} statuses compared, {} differ; setpoints applied {}, refused {}\n",
                  r.statuses_compared, r.mode_mismatches, r.setpoints_applied, r.setpoints_refused);
  for (const std::string& n : r.notes) s += "note: " + n + "\n";
  s += r.within_tolerance() ? "result: within tolerance\n" : "result: NOT within tolerance\n";
  return s;
}

std::string rerun_json(const RerunResult& r) {
  nlohmann::json j;
  j["within_tolerance"] = r.within_tolerance();
  j["tolerance_n"] = r.tolerance_n;
  j["runs"] = r.runs;
  j["steps"] = r.steps;
  j["compared"] = r.compared;
  j["missing_in_rerun"] = r.missing_in_rerun;
  j["extra_in_rerun"] = r.extra_in_rerun;
  j["max_abs_diff_x_n"] = r.max_abs_diff_x_n;
  j["max_abs_diff_y_n"] = r.max_abs_diff_y_n;
  j["max_abs_diff_z_nm"] = r.max_abs_diff_z_nm;
  j["rms_diff_x_n"] = r.rms_diff_x_n;
  j["rms_diff_y_n"] = r.rms_diff_y_n;
  j["rms_diff_z_nm"] = r.rms_diff_z_nm;
  j["diverged"] = r.diverged;
  j["first_divergence_sequence"] = r.first_divergence_sequence
                                       ? nlohmann::json(*r.first_divergence_sequence)
                                       : nlohmann::json(nullptr);
  nlohmann::json ds = nlohmann::json::array();
  for (const RerunDivergence& d : r.divergences) {
    ds.push_back({{"follower_id", d.follower_id},
                  {"sequence_number", d.sequence_number},
                  {"source_time_ns", d.source_time_ns},
                  {"recorded", {d.recorded_x_n, d.recorded_y_n, d.recorded_z_nm}},
                  {"rerun", {d.rerun_x_n, d.rerun_y_n, d.rerun_z_nm}}});
  }
  j["divergences"] = ds;
  j["statuses_compared"] = r.statuses_compared;
  j["mode_mismatches"] = r.mode_mismatches;
  j["setpoints_applied"] = r.setpoints_applied;
  j["setpoints_refused"] = r.setpoints_refused;
  j["notes"] = r.notes;
  return j.dump(2) + "\n";
}

}  // namespace alongside::follower
