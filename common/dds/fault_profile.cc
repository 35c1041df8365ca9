#include "common/dds/fault_profile.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

namespace alongside::dds {

namespace {

namespace pb = google::protobuf;

struct Problem {
  int line = 0;
  int column = 0;
  std::string field;
  std::string message;
};

[[noreturn]] void refuse(const std::string& source, const std::vector<Problem>& problems) {
  std::string what;
  for (const Problem& p : problems) {
    if (!what.empty()) what += '\n';
    what += source;
    if (p.line > 0) what += ":" + std::to_string(p.line);
    if (p.column > 0) what += ":" + std::to_string(p.column);
    what += ": ";
    if (!p.field.empty()) what += p.field + ": ";
    what += p.message;
  }
  throw FaultProfileError(what, source, problems.front().line, problems.front().field);
}

class Collector : public pb::io::ErrorCollector {
 public:
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    problems.push_back({line + 1, column + 1, "", message});
  }
  void AddWarning(int line, pb::io::ColumnNumber column, const std::string& message) override {
    problems.push_back({line + 1, column + 1, "", message});
  }
  std::vector<Problem> problems;
};

/// The protobuf parser reports an unknown field at the token after its name; move the problem
/// back to the name and record it as the field.
void point_at_name(std::string_view text, Problem* p) {
  const std::string marker = "has no field named \"";
  const auto at = p->message.find(marker);
  if (at == std::string::npos) return;
  const auto begin = at + marker.size();
  const auto end = p->message.find('"', begin);
  if (end == std::string::npos) return;
  const std::string name = p->message.substr(begin, end - begin);
  p->field = name;
  std::size_t limit = 0;
  for (int line = 1; line < p->line && limit != std::string_view::npos; ++line) {
    limit = text.find('\n', limit);
    if (limit != std::string_view::npos) ++limit;
  }
  if (limit == std::string_view::npos) return;
  limit = std::min(text.size(), limit + static_cast<std::size_t>(std::max(p->column - 1, 0)));
  const auto pos = text.rfind(name, limit);
  if (pos == std::string_view::npos) return;
  const auto line_start = text.rfind('\n', pos);
  p->line =
      static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n')) + 1;
  p->column =
      static_cast<int>(pos - (line_start == std::string_view::npos ? 0 : line_start + 1)) + 1;
}

/// Lines of field paths ("rule[0].loss.bernoulli.p") in the parsed text.
class Lines {
 public:
  void index(const pb::Message& m, const pb::TextFormat::ParseInfoTree& tree,
             const std::string& prefix) {
    const pb::Descriptor* d = m.GetDescriptor();
    const pb::Reflection* r = m.GetReflection();
    for (int i = 0; i < d->field_count(); ++i) {
      const pb::FieldDescriptor* f = d->field(i);
      const std::string path = prefix.empty() ? f->name() : prefix + "." + f->name();
      const bool message = f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE;
      if (!f->is_repeated()) {
        const auto loc = tree.GetLocation(f, -1);
        if (loc.line >= 0) lines_[path] = loc.line + 1;
        if (message && r->HasField(m, f)) {
          if (const auto* nested = tree.GetTreeForNested(f, -1)) {
            index(r->GetMessage(m, f), *nested, path);
          }
        }
        continue;
      }
      for (int k = 0; k < r->FieldSize(m, f); ++k) {
        const std::string element = path + "[" + std::to_string(k) + "]";
        const auto loc = tree.GetLocation(f, k);
        if (loc.line >= 0) {
          lines_[element] = loc.line + 1;
          if (!lines_.count(path)) lines_[path] = loc.line + 1;
        }
        if (message) {
          if (const auto* nested = tree.GetTreeForNested(f, k)) {
            index(r->GetRepeatedMessage(m, f, k), *nested, element);
          }
        }
      }
    }
  }

  /// The line of `path` or of its nearest recorded ancestor; 1 if none.
  int find(std::string path) const {
    while (!path.empty()) {
      if (auto it = lines_.find(path); it != lines_.end()) return it->second;
      const auto cut = path.find_last_of(".[");
      path = cut == std::string::npos ? std::string() : path.substr(0, cut);
    }
    return 1;
  }

 private:
  std::map<std::string, int> lines_;
};

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

class Validator {
 public:
  explicit Validator(const Lines& lines) : lines_(lines) {}

  void fail(const std::string& field, const std::string& message) {
    problems_.push_back({lines_.find(field), 0, field, message});
  }

  void probability(const std::string& field, double v) {
    if (!std::isfinite(v) || v < 0.0) {
      fail(field, "probability " + num(v) + " is outside [0, 1]");
    } else if (v > 1.0) {
      fail(field, "probability " + num(v) + " is above 1 (more than 100 %)");
    }
  }

  void non_negative_ms(const std::string& field, double v) {
    constexpr double kMaxMs = 600'000.0;  // 10 min: anything longer is a blackout
    if (!std::isfinite(v) || v < 0.0 || v > kMaxMs) {
      fail(field, num(v) + " ms is outside [0, " + num(kMaxMs) + "] ms");
    }
  }

  void gilbert_elliott(const std::string& at, const faults::GilbertElliott& ge) {
    const bool chain = ge.has_p_good_to_bad() || ge.has_p_bad_to_good();
    const bool burst = ge.has_loss_rate() || ge.has_mean_burst_messages() || ge.has_mean_burst_s();
    if (ge.has_loss_in_good()) probability(at + ".loss_in_good", ge.loss_in_good());
    if (ge.has_loss_in_bad()) probability(at + ".loss_in_bad", ge.loss_in_bad());
    if (chain && burst) {
      fail(at,
           "give either p_good_to_bad and p_bad_to_good, or loss_rate with mean_burst_messages "
           "or mean_burst_s, not both");
      return;
    }
    if (chain) {
      if (!ge.has_p_good_to_bad() || !ge.has_p_bad_to_good()) {
        fail(at, "p_good_to_bad and p_bad_to_good go together");
        return;
      }
      probability(at + ".p_good_to_bad", ge.p_good_to_bad());
      probability(at + ".p_bad_to_good", ge.p_bad_to_good());
      if (ge.p_bad_to_good() == 0.0) fail(at + ".p_bad_to_good", "0 never leaves the bad state");
      return;
    }
    if (!burst) {
      fail(at, "needs p_good_to_bad and p_bad_to_good, or loss_rate and a mean burst");
      return;
    }
    if (!ge.has_loss_rate()) {
      fail(at + ".loss_rate", "missing (needed with mean_burst_messages/mean_burst_s)");
      return;
    }
    if (ge.has_mean_burst_messages() == ge.has_mean_burst_s()) {
      fail(at, "give exactly one of mean_burst_messages and mean_burst_s");
      return;
    }
    probability(at + ".loss_rate", ge.loss_rate());
    const double k = ge.has_loss_in_good() ? ge.loss_in_good() : 0.0;
    const double h = ge.has_loss_in_bad() ? ge.loss_in_bad() : 1.0;
    if (!(ge.loss_rate() >= k && ge.loss_rate() < h)) {
      fail(at + ".loss_rate", num(ge.loss_rate()) + " is outside [loss_in_good, loss_in_bad) = [" +
                                  num(k) + ", " + num(h) + ")");
      return;
    }
    if (ge.has_mean_burst_messages()) {
      if (!(ge.mean_burst_messages() >= 1.0) || !std::isfinite(ge.mean_burst_messages())) {
        fail(at + ".mean_burst_messages", num(ge.mean_burst_messages()) + " is below 1 message");
      } else if (!gilbert_elliott_from_burst_messages(ge.loss_rate(), ge.mean_burst_messages(), k,
                                                      h)) {
        fail(at + ".mean_burst_messages",
             "no chain has this burst and loss_rate (p_good_to_bad would exceed 1)");
      }
    } else if (!(ge.mean_burst_s() > 0.0) || !std::isfinite(ge.mean_burst_s())) {
      fail(at + ".mean_burst_s", num(ge.mean_burst_s()) + " s is not > 0");
    }
  }

  void rule(const std::string& at, const faults::FaultRule& r) {
    if (r.topic_size() > 0 && r.direction() != faults::SEND &&
        r.direction() != faults::DIRECTION_UNSPECIFIED) {
      fail(at + ".topic",
           "topic selection works on the send direction only (received RTPS data names the "
           "remote writer, not a topic)");
    }
    for (int i = 0; i < r.topic_size(); ++i) {
      if (r.topic(i).empty()) fail(at + ".topic[" + std::to_string(i) + "]", "empty topic name");
    }
    if (r.has_loss()) {
      if (r.loss().has_bernoulli()) {
        probability(at + ".loss.bernoulli.p", r.loss().bernoulli().p());
      } else if (r.loss().has_gilbert_elliott()) {
        gilbert_elliott(at + ".loss.gilbert_elliott", r.loss().gilbert_elliott());
      } else {
        fail(at + ".loss", "give bernoulli or gilbert_elliott");
      }
    }
    non_negative_ms(at + ".delay_ms", r.delay_ms());
    non_negative_ms(at + ".jitter_ms", r.jitter_ms());
    probability(at + ".duplicate_p", r.duplicate_p());
    probability(at + ".reorder_p", r.reorder_p());
    non_negative_ms(at + ".reorder_window_ms", r.reorder_window_ms());
    if (r.reorder_p() > 0.0 && !(r.reorder_window_ms() > 0.0)) {
      fail(at + ".reorder_window_ms", "must be > 0 ms when reorder_p > 0");
    }
    for (int i = 0; i < r.blackout_size(); ++i) {
      const std::string b = at + ".blackout[" + std::to_string(i) + "]";
      const auto& w = r.blackout(i);
      if (!std::isfinite(w.start_s()) || w.start_s() < 0.0) {
        fail(b + ".start_s", num(w.start_s()) + " s is not >= 0");
      }
      if (!std::isfinite(w.duration_s()) || !(w.duration_s() > 0.0)) {
        fail(b + ".duration_s", num(w.duration_s()) + " s is not > 0");
      }
    }
  }

  void profile(const faults::FaultProfile& p) {
    if (p.epoch_unix_ns() < 0) fail("epoch_unix_ns", "must be >= 0 (0: participant start)");
    if (p.rule_size() == 0) fail("rule", "a fault profile needs at least one rule");
    for (int i = 0; i < p.rule_size(); ++i) rule("rule[" + std::to_string(i) + "]", p.rule(i));
  }

  const std::vector<Problem>& problems() const { return problems_; }

 private:
  const Lines& lines_;
  std::vector<Problem> problems_;
};

}  // namespace

faults::FaultProfile parse_fault_profile(std::string_view text, const std::string& source) {
  Collector errors;
  pb::TextFormat::ParseInfoTree tree;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  faults::FaultProfile profile;
  if (!parser.ParseFromString(std::string(text), &profile)) {
    std::vector<Problem> problems = errors.problems;
    if (problems.empty()) problems.push_back({0, 0, "", "cannot parse text format"});
    for (Problem& p : problems) point_at_name(text, &p);
    refuse(source, problems);
  }
  Lines lines;
  lines.index(profile, tree, "");
  Validator v(lines);
  v.profile(profile);
  if (!v.problems().empty()) refuse(source, v.problems());
  return profile;
}

faults::FaultProfile load_fault_profile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw FaultProfileError(path + ": cannot read the fault profile", path, 0, "");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_fault_profile(text.str(), path);
}

FaultEngineConfig engine_config(const faults::FaultProfile& profile) {
  FaultEngineConfig c;
  c.seed = profile.seed();
  c.include_discovery = profile.include_discovery();
  for (int i = 0; i < profile.rule_size(); ++i) {
    const faults::FaultRule& r = profile.rule(i);
    FaultRuleSpec s;
    s.name = r.name().empty() ? "rule[" + std::to_string(i) + "]" : r.name();
    s.direction = r.direction() == faults::RECEIVE ? FaultDirection::kReceive
                  : r.direction() == faults::BOTH  ? FaultDirection::kBoth
                                                   : FaultDirection::kSend;
    s.topics.assign(r.topic().begin(), r.topic().end());
    if (r.loss().has_bernoulli()) s.bernoulli_p = r.loss().bernoulli().p();
    if (r.loss().has_gilbert_elliott()) {
      const auto& ge = r.loss().gilbert_elliott();
      const double k = ge.has_loss_in_good() ? ge.loss_in_good() : 0.0;
      const double h = ge.has_loss_in_bad() ? ge.loss_in_bad() : 1.0;
      if (ge.has_p_good_to_bad()) {
        GilbertElliottParams p;
        p.p_good_to_bad = ge.p_good_to_bad();
        p.p_bad_to_good = ge.p_bad_to_good();
        p.loss_in_good = k;
        p.loss_in_bad = h;
        s.gilbert_elliott = p;
      } else if (ge.has_mean_burst_messages()) {
        s.gilbert_elliott =
            gilbert_elliott_from_burst_messages(ge.loss_rate(), ge.mean_burst_messages(), k, h);
      } else {
        s.gilbert_elliott =
            gilbert_elliott_from_burst_seconds(ge.loss_rate(), ge.mean_burst_s(), k, h);
      }
    }
    s.delay_ms = r.delay_ms();
    s.jitter_ms = r.jitter_ms();
    s.jitter_shape =
        r.jitter_distribution() == faults::NORMAL ? JitterShape::kNormal : JitterShape::kUniform;
    s.duplicate_p = r.duplicate_p();
    s.reorder_p = r.reorder_p();
    s.reorder_window_ms = r.reorder_window_ms();
    for (const auto& b : r.blackout()) s.blackouts.push_back({b.start_s(), b.duration_s()});
    c.rules.push_back(std::move(s));
  }
  return c;
}

}  // namespace alongside::dds
