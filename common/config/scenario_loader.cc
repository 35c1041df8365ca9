#include "common/config/scenario_loader.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <utility>

#include "common/config/builtin_scenarios.h"

namespace alongside::config {

namespace {

namespace pb = google::protobuf;
using pb::Descriptor;
using pb::FieldDescriptor;
using pb::Message;
using pb::Reflection;

// ---------------------------------------------------------------------------------------------
// Small string helpers.

std::string ToLower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view Trim(std::string_view s) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Shortest text that reads back as the same double ("0.1", "1e+06", "nan").
std::string FormatNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, result.ptr);
}

// Six significant digits, for derived quantities such as eigenvalues.
std::string FormatShort(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

std::string JoinPath(const std::string& parent, const std::string& name) {
  return parent.empty() ? name : parent + "." + name;
}

std::string IndexPath(const std::string& path, int index) {
  return path + "[" + std::to_string(index) + "]";
}

// "a.b[2]" -> "a.b" -> "a" -> "".
std::string ParentPath(const std::string& path) {
  if (!path.empty() && path.back() == ']') {
    const auto open = path.rfind('[');
    if (open != std::string::npos) return path.substr(0, open);
  }
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? std::string() : path.substr(0, dot);
}

// Whether `path` is `ancestor` or lies below it.
bool IsSameOrBelow(const std::string& path, const std::string& ancestor) {
  if (path.size() < ancestor.size() || path.compare(0, ancestor.size(), ancestor) != 0) {
    return false;
  }
  return path.size() == ancestor.size() || path[ancestor.size()] == '.' ||
         path[ancestor.size()] == '[';
}

std::string FieldNames(const Descriptor* d) {
  std::string out;
  for (int i = 0; i < d->field_count(); ++i) {
    if (i > 0) out += ", ";
    out += d->field(i)->name();
  }
  return out;
}

// Enum value names, without the UNSPECIFIED (0) value unless `with_zero`.
std::string EnumNames(const pb::EnumDescriptor* e, bool with_zero, const char* separator) {
  std::string out;
  for (int i = 0; i < e->value_count(); ++i) {
    if (!with_zero && e->value(i)->number() == 0) continue;
    if (!out.empty()) out += separator;
    out += e->value(i)->name();
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Problems and where they are.

struct Issue {
  std::string source;  // File name, "builtin:<id>" or "--set <override>".
  int line = 0;        // 1-based; 0 if unknown.
  int column = 0;      // 1-based; 0 if unknown.
  std::string path;    // Field path; empty for syntax errors.
  std::string message;
};

std::string FormatIssue(const Issue& issue) {
  std::string out = issue.source;
  if (issue.line > 0) {
    out += ":" + std::to_string(issue.line);
    if (issue.column > 0) out += ":" + std::to_string(issue.column);
  }
  out += ": ";
  if (!issue.path.empty()) out += issue.path + ": ";
  return out + issue.message;
}

[[noreturn]] void ThrowIssues(const std::vector<Issue>& issues) {
  std::string what;
  for (const Issue& issue : issues) {
    if (!what.empty()) what += '\n';
    what += FormatIssue(issue);
  }
  const Issue& first = issues.front();
  throw ConfigError(what, first.source, first.line, first.path);
}

// The 1-based line at which each field path appears in a parsed document.
class LineIndex {
 public:
  void Add(const std::string& path, int line) { lines_.emplace(path, line); }

  // Line of `path`, or of its nearest recorded ancestor; 0 if none.
  int Find(std::string path) const {
    while (true) {
      const auto it = lines_.find(path);
      if (it != lines_.end()) return it->second;
      if (path.empty()) return 0;
      path = ParentPath(path);
    }
  }

 private:
  std::map<std::string, int> lines_;
};

// A parsed scenario's origin: its source, field lines and the paths overrides have set.
struct Document {
  std::string source;
  LineIndex lines;
  std::vector<std::pair<std::string, std::string>> overridden;  // (path, "--set ...").

  // An issue at `path`, attributed to the override that set it (or a parent of it) if any,
  // else to the document line of the path or its nearest present ancestor.
  Issue At(const std::string& path, std::string message) const {
    for (auto it = overridden.rbegin(); it != overridden.rend(); ++it) {
      if (IsSameOrBelow(path, it->first)) return {it->second, 0, 0, path, std::move(message)};
    }
    return {source, lines.Find(path), 0, path, std::move(message)};
  }
};

// ---------------------------------------------------------------------------------------------
// FieldSpec helpers.

const FieldSpec& SpecOf(const FieldDescriptor* f) { return f->options().GetExtension(spec); }

bool IsNumeric(const FieldDescriptor* f) {
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT:
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_INT64:
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_UINT64:
      return true;
    default:
      return false;
  }
}

// A numeric field's value as a double; `index` is -1 for a singular field.
double NumberOf(const Message& m, const FieldDescriptor* f, int index) {
  const Reflection* r = m.GetReflection();
  const bool rep = index >= 0;
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      return rep ? r->GetRepeatedDouble(m, f, index) : r->GetDouble(m, f);
    case FieldDescriptor::CPPTYPE_FLOAT:
      return rep ? r->GetRepeatedFloat(m, f, index) : r->GetFloat(m, f);
    case FieldDescriptor::CPPTYPE_INT32:
      return rep ? r->GetRepeatedInt32(m, f, index) : r->GetInt32(m, f);
    case FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(rep ? r->GetRepeatedInt64(m, f, index) : r->GetInt64(m, f));
    case FieldDescriptor::CPPTYPE_UINT32:
      return rep ? r->GetRepeatedUInt32(m, f, index) : r->GetUInt32(m, f);
    case FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r->GetRepeatedUInt64(m, f, index) : r->GetUInt64(m, f));
    default:
      return 0.0;
  }
}

bool HasRange(const FieldSpec& fs) { return fs.has_min() || fs.has_max() || fs.has_gt(); }

bool InRange(double v, const FieldSpec& fs) {
  return (!fs.has_min() || v >= fs.min()) && (!fs.has_max() || v <= fs.max()) &&
         (!fs.has_gt() || v > fs.gt());
}

// "[0, 10000] m", "(0, 1e+06] s", "[1, +inf) Hz".
std::string RangeText(const FieldSpec& fs) {
  std::string lo = "(-inf";
  if (fs.has_gt() && (!fs.has_min() || fs.gt() >= fs.min())) {
    lo = "(" + FormatNumber(fs.gt());
  } else if (fs.has_min()) {
    lo = "[" + FormatNumber(fs.min());
  }
  const std::string hi = fs.has_max() ? FormatNumber(fs.max()) + "]" : "+inf)";
  std::string out = lo + ", " + hi;
  if (!fs.unit().empty()) out += " " + fs.unit();
  return out;
}

// ---------------------------------------------------------------------------------------------
// Protobuf text format.

class CollectingErrorCollector : public pb::io::ErrorCollector {
 public:
  explicit CollectingErrorCollector(const std::string& source) : source_(source) {}

  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    issues_.push_back(
        {source_, line >= 0 ? line + 1 : 0, column >= 0 ? column + 1 : 0, "", message});
  }

  const std::vector<Issue>& issues() const { return issues_; }

 private:
  std::string source_;
  std::vector<Issue> issues_;
};

// Records the line of every field of `m` that appears in the parser's location tree (including
// proto3 enums written with their zero value, which have no presence).
void IndexTextLocations(const Message& m, const pb::TextFormat::ParseInfoTree& tree,
                        const std::string& prefix, LineIndex* lines) {
  const Descriptor* d = m.GetDescriptor();
  const Reflection* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const std::string path = JoinPath(prefix, f->name());
    const bool is_message = f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE;
    if (!f->is_repeated()) {
      const auto loc = tree.GetLocation(f, -1);
      if (loc.line >= 0) lines->Add(path, loc.line + 1);
      if (is_message && r->HasField(m, f)) {
        if (const auto* nested = tree.GetTreeForNested(f, -1)) {
          IndexTextLocations(r->GetMessage(m, f), *nested, path, lines);
        }
      }
      continue;
    }
    // A list (`diag: [1, 2, 3]`) records one location for all of its elements.
    for (int k = 0; k < r->FieldSize(m, f); ++k) {
      const auto loc = tree.GetLocation(f, k);
      if (loc.line >= 0) {
        if (k == 0) lines->Add(path, loc.line + 1);
        lines->Add(IndexPath(path, k), loc.line + 1);
      }
      if (is_message) {
        if (const auto* nested = tree.GetTreeForNested(f, k)) {
          IndexTextLocations(r->GetRepeatedMessage(m, f, k), *nested, IndexPath(path, k), lines);
        }
      }
    }
  }
}

// The text parser reports an unknown field or enum value at the token after the name, which
// may be on the next line. Moves `issue` back to the name itself.
void MoveToOffendingName(std::string_view text, Issue* issue) {
  std::string_view name;
  const std::string_view message = issue->message;
  for (const std::string_view marker :
       {"has no field named \"", "Unknown enumeration value of \""}) {
    const size_t start = message.find(marker);
    if (start == std::string_view::npos) continue;
    const size_t begin = start + marker.size();
    const size_t end = message.find('"', begin);
    if (end != std::string_view::npos) name = message.substr(begin, end - begin);
  }
  if (name.empty() || issue->line <= 0) return;
  // Offset of the reported position (columns count tabs as 8, close enough here).
  size_t limit = 0;
  for (int line = 1; line < issue->line; ++line) {
    limit = text.find('\n', limit);
    if (limit == std::string_view::npos) return;
    ++limit;
  }
  limit = std::min(text.size(), limit + static_cast<size_t>(std::max(issue->column - 1, 0)));
  const size_t pos = text.rfind(name, limit);
  if (pos == std::string_view::npos) return;
  const size_t line_start = text.rfind('\n', pos);
  issue->line = static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n')) + 1;
  issue->column =
      static_cast<int>(pos - (line_start == std::string_view::npos ? 0 : line_start + 1)) + 1;
}

Scenario ParseText(std::string_view text, Document* doc) {
  CollectingErrorCollector errors(doc->source);
  pb::TextFormat::ParseInfoTree tree;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  Scenario scenario;
  if (!parser.ParseFromString(std::string(text), &scenario)) {
    std::vector<Issue> issues = errors.issues();
    if (issues.empty()) issues.push_back({doc->source, 0, 0, "", "cannot parse text format"});
    for (Issue& issue : issues) MoveToOffendingName(text, &issue);
    ThrowIssues(issues);
  }
  doc->lines.Add("", 1);
  IndexTextLocations(scenario, tree, "", &doc->lines);
  return scenario;
}

// ---------------------------------------------------------------------------------------------
// JSON.

const FieldDescriptor* FindJsonField(const Descriptor* d, const std::string& key) {
  if (const FieldDescriptor* f = d->FindFieldByName(key)) return f;
  for (int i = 0; i < d->field_count(); ++i) {
    if (d->field(i)->json_name() == key) return d->field(i);
  }
  return nullptr;
}

// A minimal JSON reader that walks the document alongside the message descriptors. It records
// the line of every key as a field path and reports syntax errors and unknown field names with
// line and column, which google::protobuf::util::JsonStringToMessage does not; the conversion
// of values is left to that function.
class JsonScanner {
 public:
  JsonScanner(std::string_view text, Document* doc) : text_(text), doc_(doc) {}

  // Returns false, with issue() set, on the first syntax error or unknown field.
  bool Scan(const Descriptor* root) {
    SkipSpace();
    if (Peek() != '{') return Fail("expected '{' at the start of the scenario");
    doc_->lines.Add("", line_);
    if (!ParseObject(root, "")) return false;
    SkipSpace();
    if (pos_ < text_.size()) return Fail("unexpected text after the end of the JSON document");
    return true;
  }

  const Issue& issue() const { return issue_; }

 private:
  char Peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  int Column() const { return static_cast<int>(pos_ - line_start_) + 1; }

  void Advance() {
    if (text_[pos_] == '\n') {
      ++line_;
      line_start_ = pos_ + 1;
    }
    ++pos_;
  }

  void SkipSpace() {
    while (pos_ < text_.size() &&
           (Peek() == ' ' || Peek() == '\t' || Peek() == '\n' || Peek() == '\r')) {
      Advance();
    }
  }

  bool Fail(std::string message) {
    if (pos_ >= text_.size()) message = "unexpected end of input: " + message;
    issue_ = {doc_->source, line_, Column(), "", std::move(message)};
    return false;
  }

  // `field` is the field this value belongs to (nullptr if untyped); `element` is true for
  // the elements of a JSON array.
  bool ParseValue(const FieldDescriptor* field, bool element, const std::string& path) {
    SkipSpace();
    if (pos_ >= text_.size()) return Fail("expected a value");
    const char c = Peek();
    if (c == '{') {
      const bool is_message = field != nullptr && field->message_type() != nullptr;
      return ParseObject(is_message ? field->message_type() : nullptr, path);
    }
    if (c == '[') return ParseArray(field != nullptr && !element ? field : nullptr, path);
    if (c == '"') return ParseString(nullptr);
    return ParseLiteral();
  }

  bool ParseObject(const Descriptor* type, const std::string& path) {
    Advance();  // '{'
    SkipSpace();
    if (Peek() == '}') {
      Advance();
      return true;
    }
    while (true) {
      SkipSpace();
      if (Peek() != '"') return Fail("expected a field name in double quotes");
      const int key_line = line_;
      const int key_column = Column();
      std::string key;
      if (!ParseString(&key)) return false;
      SkipSpace();
      if (Peek() != ':') return Fail("expected ':' after \"" + key + "\"");
      Advance();
      const FieldDescriptor* f = type != nullptr ? FindJsonField(type, key) : nullptr;
      if (type != nullptr && f == nullptr) {
        issue_ = {doc_->source, key_line, key_column, "",
                  "unknown field \"" + key + "\" in message " + type->full_name()};
        return false;
      }
      const std::string child = JoinPath(path, f != nullptr ? f->name() : key);
      doc_->lines.Add(child, key_line);
      if (!ParseValue(f, false, child)) return false;
      SkipSpace();
      if (Peek() == ',') {
        Advance();
      } else if (Peek() == '}') {
        Advance();
        return true;
      } else {
        return Fail("expected ',' or '}'");
      }
    }
  }

  // `field` is the repeated field the array holds (nullptr if untyped).
  bool ParseArray(const FieldDescriptor* field, const std::string& path) {
    Advance();  // '['
    SkipSpace();
    if (Peek() == ']') {
      Advance();
      return true;
    }
    for (int i = 0;; ++i) {
      SkipSpace();
      const std::string element = field != nullptr ? IndexPath(path, i) : path;
      doc_->lines.Add(element, line_);
      if (!ParseValue(field, true, element)) return false;
      SkipSpace();
      if (Peek() == ',') {
        Advance();
      } else if (Peek() == ']') {
        Advance();
        return true;
      } else {
        return Fail("expected ',' or ']'");
      }
    }
  }

  // Reads a string; escapes are kept as written (only field names are looked at).
  bool ParseString(std::string* out) {
    Advance();  // '"'
    while (pos_ < text_.size()) {
      const char c = Peek();
      if (c == '"') {
        Advance();
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) return Fail("control character in string");
      if (c == '\\') {
        if (out != nullptr) out->push_back(c);
        Advance();
        if (pos_ >= text_.size()) break;
      }
      if (out != nullptr) out->push_back(Peek());
      Advance();
    }
    return Fail("unterminated string");
  }

  // true, false, null or a number.
  bool ParseLiteral() {
    const size_t start = pos_;
    while (pos_ < text_.size() && (std::isalnum(static_cast<unsigned char>(Peek())) ||
                                   Peek() == '+' || Peek() == '-' || Peek() == '.')) {
      Advance();
    }
    const std::string_view word = text_.substr(start, pos_ - start);
    if (word.empty()) return Fail(std::string("unexpected character '") + Peek() + "'");
    const bool number =
        std::isdigit(static_cast<unsigned char>(word.front())) || word.front() == '-';
    if (!number && word != "true" && word != "false" && word != "null") {
      pos_ = start;
      return Fail("invalid value '" + std::string(word) + "'");
    }
    return true;
  }

  std::string_view text_;
  Document* doc_;
  size_t pos_ = 0;
  int line_ = 1;
  size_t line_start_ = 0;
  Issue issue_;
};

Scenario ParseJson(std::string_view text, Document* doc) {
  JsonScanner scanner(text, doc);
  if (!scanner.Scan(Scenario::descriptor())) ThrowIssues({scanner.issue()});
  pb::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  Scenario scenario;
  const auto status = pb::util::JsonStringToMessage(std::string(text), &scenario, options);
  if (!status.ok()) {
    // Messages look like "(leader.model): invalid value ..."; use the path for the line.
    const auto status_message = status.message();
    std::string message(status_message.data(), status_message.size());
    std::string path;
    const size_t close = message.find("): ");
    if (!message.empty() && message.front() == '(' && close != std::string::npos) {
      path = message.substr(1, close - 1);
      message = message.substr(close + 3);
    }
    ThrowIssues({{doc->source, path.empty() ? 0 : doc->lines.Find(path), 0, path, message}});
  }
  return scenario;
}

// ---------------------------------------------------------------------------------------------
// Overrides: "path=value".

struct PathStep {
  std::string name;
  int index = -1;  // -1: no [index] given.
};

// "leader.plan[0].sine.speed_m_s" -> {leader}, {plan, 0}, {sine}, {speed_m_s}.
std::optional<std::vector<PathStep>> ParsePath(std::string_view path) {
  std::vector<PathStep> steps;
  while (true) {
    const size_t dot = path.find('.');
    std::string_view part = path.substr(0, dot);
    PathStep step;
    const size_t open = part.find('[');
    if (open != std::string_view::npos) {
      if (part.back() != ']') return std::nullopt;
      const std::string_view digits = part.substr(open + 1, part.size() - open - 2);
      const auto result = std::from_chars(digits.data(), digits.data() + digits.size(), step.index);
      if (digits.empty() || result.ec != std::errc() ||
          result.ptr != digits.data() + digits.size() || step.index < 0) {
        return std::nullopt;
      }
      part = part.substr(0, open);
    }
    const bool valid_name =
        !part.empty() && !std::isdigit(static_cast<unsigned char>(part.front())) &&
        std::all_of(part.begin(), part.end(),
                    [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
    if (!valid_name) return std::nullopt;
    step.name = std::string(part);
    steps.push_back(std::move(step));
    if (dot == std::string_view::npos) return steps;
    path.remove_prefix(dot + 1);
  }
}

template <typename T>
std::optional<T> ParseNumber(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  T value{};
  const char* end = text.data() + text.size();
  const auto result = std::from_chars(text.data(), end, value);
  if (text.empty() || result.ec != std::errc() || result.ptr != end) return std::nullopt;
  return value;
}

std::optional<bool> ParseBool(std::string_view text) {
  const std::string lower = ToLower(text);
  if (lower == "true" || lower == "1") return true;
  if (lower == "false" || lower == "0") return false;
  return std::nullopt;
}

std::optional<int> ParseEnum(const pb::EnumDescriptor* e, std::string_view text) {
  const std::string lower = ToLower(text);
  for (int i = 0; i < e->value_count(); ++i) {
    if (ToLower(e->value(i)->name()) == lower) return e->value(i)->number();
  }
  return std::nullopt;
}

// Stores `value` into a singular field (index -1), into element `index` of a repeated field,
// or appends it when index equals the field size.
template <typename T, typename Set, typename SetRepeated, typename Add>
void Store(Message* m, const FieldDescriptor* f, int index, T value, Set set,
           SetRepeated set_repeated, Add add) {
  const Reflection* r = m->GetReflection();
  if (index < 0) {
    (r->*set)(m, f, std::move(value));
  } else if (index == r->FieldSize(*m, f)) {
    (r->*add)(m, f, std::move(value));
  } else {
    (r->*set_repeated)(m, f, index, std::move(value));
  }
}

// Parses `text` as one value of scalar field `f` and stores it (see Store). Returns a
// description of the expected value on failure, an empty string on success.
std::string StoreScalar(Message* m, const FieldDescriptor* f, int index, std::string_view text) {
  using R = Reflection;
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE: {
      const auto v = ParseNumber<double>(text);
      if (!v) return "a number";
      Store(m, f, index, *v, &R::SetDouble, &R::SetRepeatedDouble, &R::AddDouble);
      return {};
    }
    case FieldDescriptor::CPPTYPE_FLOAT: {
      const auto v = ParseNumber<float>(text);
      if (!v) return "a number";
      Store(m, f, index, *v, &R::SetFloat, &R::SetRepeatedFloat, &R::AddFloat);
      return {};
    }
    case FieldDescriptor::CPPTYPE_INT32: {
      const auto v = ParseNumber<int32_t>(text);
      if (!v) return "a 32-bit integer";
      Store(m, f, index, *v, &R::SetInt32, &R::SetRepeatedInt32, &R::AddInt32);
      return {};
    }
    case FieldDescriptor::CPPTYPE_INT64: {
      const auto v = ParseNumber<int64_t>(text);
      if (!v) return "a 64-bit integer";
      Store(m, f, index, *v, &R::SetInt64, &R::SetRepeatedInt64, &R::AddInt64);
      return {};
    }
    case FieldDescriptor::CPPTYPE_UINT32: {
      const auto v = ParseNumber<uint32_t>(text);
      if (!v) return "a non-negative 32-bit integer";
      Store(m, f, index, *v, &R::SetUInt32, &R::SetRepeatedUInt32, &R::AddUInt32);
      return {};
    }
    case FieldDescriptor::CPPTYPE_UINT64: {
      const auto v = ParseNumber<uint64_t>(text);
      if (!v) return "a non-negative 64-bit integer";
      Store(m, f, index, *v, &R::SetUInt64, &R::SetRepeatedUInt64, &R::AddUInt64);
      return {};
    }
    case FieldDescriptor::CPPTYPE_BOOL: {
      const auto v = ParseBool(text);
      if (!v) return "true or false";
      Store(m, f, index, *v, &R::SetBool, &R::SetRepeatedBool, &R::AddBool);
      return {};
    }
    case FieldDescriptor::CPPTYPE_ENUM: {
      const auto v = ParseEnum(f->enum_type(), text);
      if (!v) return "one of " + EnumNames(f->enum_type(), true, ", ");
      Store(m, f, index, *v, &R::SetEnumValue, &R::SetRepeatedEnumValue, &R::AddEnumValue);
      return {};
    }
    case FieldDescriptor::CPPTYPE_STRING:
      Store(m, f, index, std::string(text), &R::SetString, &R::SetRepeatedString, &R::AddString);
      return {};
    case FieldDescriptor::CPPTYPE_MESSAGE:
      break;
  }
  return "a scalar";
}

// "[1, 2, 3]" or "1,2,3" -> {"1", "2", "3"}; "[]" -> {}.
std::vector<std::string_view> SplitList(std::string_view text) {
  text = Trim(text);
  if (text.size() >= 2 && text.front() == '[' && text.back() == ']') {
    text = Trim(text.substr(1, text.size() - 2));
  }
  std::vector<std::string_view> items;
  if (text.empty()) return items;
  while (true) {
    const size_t comma = text.find(',');
    items.push_back(Trim(text.substr(0, comma)));
    if (comma == std::string_view::npos) return items;
    text.remove_prefix(comma + 1);
  }
}

// Applies one "path=value" override to `scenario`. Problems go to `issues`; the path is
// recorded in `doc` so validation errors on it name the override.
void ApplyOverride(const std::string& text, Scenario* scenario, Document* doc,
                   std::vector<Issue>* issues) {
  const std::string source = "--set " + text;
  const auto fail = [&](std::string path, std::string message) {
    issues->push_back({source, 0, 0, std::move(path), std::move(message)});
  };
  const size_t eq = text.find('=');
  if (eq == std::string::npos) return fail("", "expected path=value");
  const std::string_view path_text = Trim(std::string_view(text).substr(0, eq));
  const std::string_view value = Trim(std::string_view(text).substr(eq + 1));
  const auto steps = ParsePath(path_text);
  if (!steps) {
    return fail("", "malformed field path \"" + std::string(path_text) +
                        "\" (expected names separated by '.', with [index] on repeated fields)");
  }

  Message* m = scenario;
  std::string path;
  for (size_t k = 0; k < steps->size(); ++k) {
    const PathStep& step = (*steps)[k];
    const bool last = k + 1 == steps->size();
    const Descriptor* d = m->GetDescriptor();
    const Reflection* r = m->GetReflection();
    const FieldDescriptor* f = d->FindFieldByName(step.name);
    const std::string name_path = JoinPath(path, step.name);
    if (f == nullptr) {
      return fail(name_path, "unknown field \"" + step.name + "\" in " + d->full_name() +
                                 " (fields: " + FieldNames(d) + ")");
    }
    if (step.index >= 0 && !f->is_repeated()) {
      return fail(name_path, "\"" + step.name + "\" is not repeated and takes no [index]");
    }
    const int size = f->is_repeated() ? r->FieldSize(*m, f) : 0;
    if (step.index > size) {
      return fail(name_path, "index " + std::to_string(step.index) + " out of range (\"" +
                                 step.name + "\" has " + std::to_string(size) + " elements; [" +
                                 std::to_string(size) + "] appends one)");
    }
    path = step.index >= 0 ? IndexPath(name_path, step.index) : name_path;
    const bool is_message = f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE;

    if (!last) {
      if (!is_message) {
        return fail(name_path, "\"" + step.name + "\" is a " + f->type_name() +
                                   ", not a message, so it has no field \"" + (*steps)[k + 1].name +
                                   "\"");
      }
      if (f->is_repeated() && step.index < 0) {
        return fail(name_path, "\"" + step.name + "\" is repeated; select an element, e.g. " +
                                   step.name + "[0]");
      }
      if (!f->is_repeated()) {
        m = r->MutableMessage(m, f);
      } else if (step.index == size) {
        m = r->AddMessage(m, f);
      } else {
        m = r->MutableRepeatedMessage(m, f, step.index);
      }
      continue;
    }

    if (is_message) {
      return fail(path, "\"" + step.name + "\" is a message; set one of its fields (" +
                            FieldNames(f->message_type()) + ")");
    }
    const FieldSpec& fs = SpecOf(f);
    const std::string unit = fs.unit().empty() ? "" : " in " + fs.unit();
    if (f->is_repeated() && step.index < 0) {
      const auto items = SplitList(value);
      r->ClearField(m, f);
      for (size_t i = 0; i < items.size(); ++i) {
        const std::string expected = StoreScalar(m, f, static_cast<int>(i), items[i]);
        if (!expected.empty()) {
          return fail(path, "cannot parse element " + std::to_string(i) + " \"" +
                                std::string(items[i]) + "\" as " + f->type_name() + " (expected " +
                                expected + unit + ", list as [a, b, c])");
        }
      }
    } else {
      const std::string expected = StoreScalar(m, f, step.index, value);
      if (!expected.empty()) {
        return fail(path, "cannot parse \"" + std::string(value) + "\" as " + f->type_name() +
                              " (expected " + expected + unit + ")");
      }
    }
    doc->overridden.emplace_back(path, source);
  }
}

// ---------------------------------------------------------------------------------------------
// Validation.

class Validator {
 public:
  explicit Validator(const Document& doc) : doc_(doc) {}

  std::vector<Issue> Run(const Scenario& s) {
    manipulator_ = s.has_manipulator();
    if (manipulator_) CheckManipulatorScenario(s);
    Walk(s, "");
    CheckRates(s);
    CheckCoordination(s);
    CheckSetpoints(s);
    CheckLink(s);
    return std::move(issues_);
  }

 private:
  void Add(const std::string& path, std::string message) {
    issues_.push_back(doc_.At(path, std::move(message)));
  }

  // Checks every field of `m` against its FieldSpec, recursing into present sub-messages.
  void Walk(const Message& m, const std::string& path) {
    const Descriptor* d = m.GetDescriptor();
    const size_t issues_before = issues_.size();
    for (int i = 0; i < d->field_count(); ++i) {
      CheckField(m, d->field(i), JoinPath(path, d->field(i)->name()));
    }
    // Every oneof in the schema is a choice that must be made (Manoeuvre.kind).
    for (int i = 0; i < d->real_oneof_decl_count(); ++i) {
      const pb::OneofDescriptor* oneof = d->oneof_decl(i);
      if (m.GetReflection()->GetOneofFieldDescriptor(m, oneof) != nullptr) continue;
      std::string names;
      for (int j = 0; j < oneof->field_count(); ++j) {
        names += (j > 0 ? ", " : "") + oneof->field(j)->name();
      }
      Add(path, "exactly one of " + names + " must be set");
    }
    // Matrix checks only make sense once the elements themselves are valid.
    const auto* gain = pb::DynamicCastToGenerated<Gain3>(&m);
    if (gain != nullptr && issues_.size() == issues_before) CheckGain(*gain, path);
  }

  void CheckField(const Message& m, const FieldDescriptor* f, const std::string& path) {
    const Reflection* r = m.GetReflection();
    const FieldSpec& fs = SpecOf(f);
    if (f->is_repeated()) {
      const int n = r->FieldSize(m, f);
      if (fs.sizes_size() > 0 &&
          std::find(fs.sizes().begin(), fs.sizes().end(), n) == fs.sizes().end()) {
        std::string sizes;
        for (int i = 0; i < fs.sizes_size(); ++i) {
          sizes += (i > 0 ? " or " : "") + std::to_string(fs.sizes(i));
        }
        Add(path, "has " + std::to_string(n) + " elements (allowed: " + sizes + ")");
      }
      for (int i = 0; i < n; ++i) {
        const std::string element = IndexPath(path, i);
        if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
          Walk(r->GetRepeatedMessage(m, f, i), element);
        } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_ENUM) {
          CheckEnum(f, r->GetRepeatedEnumValue(m, f, i), false, element);
        } else if (IsNumeric(f)) {
          CheckNumber(NumberOf(m, f, i), fs, element);
        }
      }
      return;
    }
    if (f->has_presence() && !r->HasField(m, f)) {
      if (fs.required() && !(manipulator_ && IsVesselOnly(path))) {
        Add(path, "required field is missing");
      }
      return;
    }
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      Walk(r->GetMessage(m, f), path);
    } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_ENUM) {
      CheckEnum(f, r->GetEnumValue(m, f), fs.required(), path);
    } else if (IsNumeric(f)) {
      CheckNumber(NumberOf(m, f, -1), fs, path);
    }
  }

  void CheckEnum(const FieldDescriptor* f, int value, bool required, const std::string& path) {
    const pb::EnumDescriptor* e = f->enum_type();
    if (e->FindValueByNumber(value) == nullptr) {
      Add(path, "unknown value " + std::to_string(value) +
                    " (allowed: " + EnumNames(e, false, ", ") + ")");
    } else if (required && value == 0) {
      Add(path, "required field is missing (allowed: " + EnumNames(e, false, ", ") + ")");
    }
  }

  void CheckNumber(double v, const FieldSpec& fs, const std::string& path) {
    const std::string allowed = HasRange(fs) ? " (allowed: " + RangeText(fs) + ")" : "";
    if (!std::isfinite(v)) {
      Add(path, "value " + FormatNumber(v) + " is not a finite number" + allowed);
    } else if (!InRange(v, fs)) {
      Add(path, "value " + FormatNumber(v) + " is out of range" + allowed);
    }
  }

  // A gain is exactly one of diag/full, full is symmetric, and the matrix is positive definite.
  void CheckGain(const Gain3& g, const std::string& path) {
    const int nd = g.diag_size();
    const int nf = g.full_size();
    if ((nd > 0) == (nf > 0)) {
      Add(path, nd > 0 ? "give exactly one of diag and full, not both"
                       : "empty gain: give diag (3 values) or full (9 values, row-major)");
      return;
    }
    if ((nd > 0 && nd != 3) || (nf > 0 && nf != 9)) return;  // Excluded by the sizes spec.
    const Eigen::Matrix3d k = gain_matrix(g);
    if (nf > 0) {
      const double tolerance = 1e-9 * std::max(1.0, k.cwiseAbs().maxCoeff());
      for (int i = 0; i < 3; ++i) {
        for (int j = i + 1; j < 3; ++j) {
          if (std::abs(k(i, j) - k(j, i)) > tolerance) {
            Add(path, "full matrix is not symmetric: full[" + std::to_string(3 * i + j) +
                          "] = " + FormatNumber(k(i, j)) + " but full[" +
                          std::to_string(3 * j + i) + "] = " + FormatNumber(k(j, i)));
            return;
          }
        }
      }
    }
    if (Eigen::LLT<Eigen::Matrix3d>(k).info() != Eigen::Success) {
      const Eigen::Vector3d ev =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(k, Eigen::EigenvaluesOnly).eigenvalues();
      Add(path, "not positive definite (eigenvalues " + FormatShort(ev(0)) + ", " +
                    FormatShort(ev(1)) + ", " + FormatShort(ev(2)) + ")");
    }
  }

  void CheckRates(const Scenario& s) {
    if (!s.has_plant_rate_hz() || !s.has_control_rate_hz()) return;
    const double plant = s.plant_rate_hz();
    const double control = s.control_rate_hz();
    if (!std::isfinite(plant) || !std::isfinite(control) || plant <= 0 || control <= 0) return;
    const double ratio = plant / control;
    const double n = std::round(ratio);
    if (n < 1 || std::abs(ratio - n) > 1e-9 * ratio) {
      Add("plant_rate_hz", FormatNumber(plant) + " Hz is not an integer multiple of " +
                               "control_rate_hz " + FormatNumber(control) + " Hz");
    }
  }

  void CheckCoordination(const Scenario& s) {
    if (!s.has_coordination()) return;
    const Coordination& c = s.coordination();

    if (!c.has_gains()) return;
    std::vector<std::string> needed = {"kp", "kd", "l1", "l2"};
    if (c.feedback() == STATE) needed.push_back("lambda");
    if (c.scheme() == VIRTUAL_VEHICLE && c.feedback() == OUTPUT) {
      needed.push_back("a");
      needed.push_back("b");
    }
    const Reflection* r = c.gains().GetReflection();
    for (const std::string& name : needed) {
      if (!r->HasField(c.gains(), Gains::descriptor()->FindFieldByName(name))) {
        Add("coordination.gains." + name, "required field is missing (needed for scheme " +
                                              Scheme_Name(c.scheme()) + " with feedback " +
                                              Feedback_Name(c.feedback()) + ")");
      }
    }
    // The filter (4.44)-(4.45) needs A and B diagonal with positive entries.
    for (const char* name : {"a", "b"}) {
      const Gain3& g = name[0] == 'a' ? c.gains().a() : c.gains().b();
      if (g.full_size() == 9) {
        const Eigen::Matrix3d k = gain_matrix(g);
        if (!(k - Eigen::Matrix3d(k.diagonal().asDiagonal())).isZero(0.0)) {
          Add(std::string("coordination.gains.") + name,
              "must be diagonal (the velocity filter (4.44) is per axis)");
        }
      }
    }
  }

  // The top-level parts a manipulator scenario does without.
  static bool IsVesselOnly(const std::string& path) {
    return path == "leader" || path == "follower" || path == "reference";
  }

  void CheckManipulatorScenario(const Scenario& s) {
    for (const char* part : {"leader", "follower", "reference"}) {
      if (s.GetReflection()->HasField(s, Scenario::descriptor()->FindFieldByName(part))) {
        Add(part, "not used by a manipulator scenario (remove it, or remove manipulator)");
      }
    }
    if (s.setpoint_changes_size() > 0) {
      Add("setpoint_changes", "not supported by a manipulator scenario");
    }
    if (s.has_link()) Add("link", "not supported by a manipulator scenario");
    const Coordination& c = s.coordination();
    if (c.scheme() != VIRTUAL_VEHICLE || c.feedback() != STATE) {
      Add("coordination.scheme",
          "a manipulator scenario runs the virtual manipulator: scheme VIRTUAL_VEHICLE with "
          "feedback STATE");
    }
  }

  // Every offset the scenario asks for respects the minimum separation; changes in time order.
  void CheckSetpoints(const Scenario& s) {
    const double min_sep = s.reference().min_separation_m();
    if (!(min_sep > 0.0)) return;
    if (s.reference().has_distance_m() && s.reference().distance_m() < min_sep) {
      Add("reference.distance_m", FormatNumber(s.reference().distance_m()) +
                                      " m is under reference.min_separation_m " +
                                      FormatNumber(min_sep) + " m");
    }
    double last_at = -1.0;
    for (int i = 0; i < s.setpoint_changes_size(); ++i) {
      const SetpointChange& c = s.setpoint_changes(i);
      const std::string path = "setpoint_changes[" + std::to_string(i) + "]";
      if (c.has_distance_m() && c.distance_m() < min_sep) {
        Add(path + ".distance_m", FormatNumber(c.distance_m()) +
                                      " m is under reference.min_separation_m " +
                                      FormatNumber(min_sep) + " m: refused");
      }
      if (c.has_at_s() && c.at_s() < last_at) {
        Add(path + ".at_s", "changes must be in time order (" + FormatNumber(c.at_s()) +
                                " s comes after " + FormatNumber(last_at) + " s)");
      }
      if (c.has_at_s()) last_at = c.at_s();
    }
  }

  // The link's periods lie on the control grid (a report is the state at a control step), and
  // a bursty loss chain can make the bursts and gaps it is asked for.
  void CheckLink(const Scenario& s) {
    if (!s.has_link() || !s.has_control_rate_hz()) return;
    const double control = s.control_rate_hz();
    if (!std::isfinite(control) || control <= 0) return;
    const double dt = 1.0 / control;
    const Link& link = s.link();
    for (const char* name : {"report_period_s", "own_state_period_s"}) {
      const double period = name[0] == 'r' ? link.report_period_s() : link.own_state_period_s();
      if (!std::isfinite(period) || period <= 0) continue;
      const double n = std::round(period / dt);
      if (n < 1 || std::abs(period / dt - n) > 1e-6 * (period / dt)) {
        Add(std::string("link.") + name, FormatNumber(period) +
                                             " s is not a multiple of the control period " +
                                             FormatNumber(dt) + " s (1 / control_rate_hz)");
      }
    }
    const double burst = link.loss().mean_burst_s();
    const double rate = link.loss().rate();
    if (!std::isfinite(burst) || burst <= 0 || !std::isfinite(rate)) return;
    const double period = link.report_period_s() > 0 ? link.report_period_s() : dt;
    if (burst < period * (1 - 1e-9)) {
      Add("link.loss.mean_burst_s", FormatNumber(burst) + " s is shorter than the report period " +
                                        FormatNumber(period) + " s (0 for independent losses)");
    } else if (rate > 0 && rate < 1 && (1 - rate) / rate * burst < period * (1 - 1e-9)) {
      Add("link.loss.mean_burst_s", "with link.loss.rate " + FormatNumber(rate) +
                                        " the good runs between bursts of " + FormatNumber(burst) +
                                        " s would be shorter than one report period (" +
                                        FormatNumber(period) + " s): shorten the bursts");
    }
  }

  const Document& doc_;
  bool manipulator_ = false;
  std::vector<Issue> issues_;
};

// ---------------------------------------------------------------------------------------------
// Defaults.

constexpr double kAutopilotKp = 0.25;  // Leader autopilot default Kp diagonal, 1/s^2.
constexpr double kAutopilotKd = 1.0;   // Leader autopilot default Kd diagonal, 1/s.

// Whether an absent message of type `d` should be created to hold defaults: it has a field
// with a default_value, directly or in a sub-message that would itself be created.
bool HoldsDefaults(const Descriptor* d, int depth = 0) {
  if (depth > 32) return false;  // The schema is not recursive; guard anyway.
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->is_repeated() || f->real_containing_oneof() != nullptr) continue;
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (!SpecOf(f).required() && HoldsDefaults(f->message_type(), depth + 1)) return true;
    } else if (SpecOf(f).has_default_value()) {
      return true;
    }
  }
  return false;
}

void SetDefault(Message* m, const FieldDescriptor* f, double v) {
  const Reflection* r = m->GetReflection();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      return r->SetDouble(m, f, v);
    case FieldDescriptor::CPPTYPE_FLOAT:
      return r->SetFloat(m, f, static_cast<float>(v));
    case FieldDescriptor::CPPTYPE_INT32:
      return r->SetInt32(m, f, static_cast<int32_t>(v));
    case FieldDescriptor::CPPTYPE_INT64:
      return r->SetInt64(m, f, static_cast<int64_t>(v));
    case FieldDescriptor::CPPTYPE_UINT32:
      return r->SetUInt32(m, f, static_cast<uint32_t>(v));
    case FieldDescriptor::CPPTYPE_UINT64:
      return r->SetUInt64(m, f, static_cast<uint64_t>(v));
    case FieldDescriptor::CPPTYPE_BOOL:
      return r->SetBool(m, f, v != 0);
    case FieldDescriptor::CPPTYPE_ENUM:
      return r->SetEnumValue(m, f, static_cast<int>(v));
    default:
      return;
  }
}

// Sets absent optional scalars to their default_value and creates absent optional
// sub-messages that hold defaults, recursively.
void ApplyDefaults(Message* m) {
  const Descriptor* d = m->GetDescriptor();
  const Reflection* r = m->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const bool is_message = f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE;
    if (f->is_repeated()) {
      if (!is_message) continue;
      for (int k = 0; k < r->FieldSize(*m, f); ++k) {
        ApplyDefaults(r->MutableRepeatedMessage(m, f, k));
      }
    } else if (is_message) {
      if (r->HasField(*m, f) ||
          (f->real_containing_oneof() == nullptr && !SpecOf(f).presence_selects() &&
           HoldsDefaults(f->message_type()))) {
        ApplyDefaults(r->MutableMessage(m, f));
      }
    } else if (f->has_presence() && !r->HasField(*m, f) && SpecOf(f).has_default_value()) {
      SetDefault(m, f, SpecOf(f).default_value());
    }
  }
}

void ApplyScenarioDefaults(Scenario* s) {
  ApplyDefaults(s);
  Autopilot* autopilot = s->mutable_leader()->mutable_autopilot();
  if (!autopilot->has_kp()) {
    for (int i = 0; i < 3; ++i) autopilot->mutable_kp()->add_diag(kAutopilotKp);
  }
  if (!autopilot->has_kd()) {
    for (int i = 0; i < 3; ++i) autopilot->mutable_kd()->add_diag(kAutopilotKd);
  }
}

// ---------------------------------------------------------------------------------------------
// The pipeline shared by all loaders.

Scenario Finish(Scenario scenario, Document doc, const std::vector<std::string>& overrides) {
  std::vector<Issue> issues;
  for (const std::string& text : overrides) ApplyOverride(text, &scenario, &doc, &issues);
  if (!issues.empty()) ThrowIssues(issues);
  issues = Validator(doc).Run(scenario);
  if (!issues.empty()) ThrowIssues(issues);
  ApplyScenarioDefaults(&scenario);
  return scenario;
}

const internal::EmbeddedScenario* FindBuiltin(std::string_view id) {
  const std::string lower = ToLower(Trim(id));
  for (const auto& embedded : internal::EmbeddedScenarios()) {
    if (ToLower(embedded.id) == lower) return &embedded;
  }
  return nullptr;
}

std::string BuiltinIdList() {
  std::string out;
  for (const std::string& id : builtin_scenario_ids()) out += (out.empty() ? "" : ", ") + id;
  return out;
}

[[noreturn]] void ThrowUnknownBuiltin(std::string_view id) {
  throw ConfigError("unknown builtin scenario \"" + std::string(id) +
                    "\" (builtin: " + BuiltinIdList() + ")");
}

// ---------------------------------------------------------------------------------------------
// Schema description.

struct SchemaRow {
  std::string path;
  std::string type;
  std::string status;
  std::string detail;
};

void DescribeMessage(const Descriptor* d, const std::string& prefix, std::vector<SchemaRow>* rows,
                     int depth) {
  if (depth > 32) return;
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const FieldSpec& fs = SpecOf(f);
    SchemaRow row;
    row.path = JoinPath(prefix, f->name()) + (f->is_repeated() ? "[]" : "");
    if (f->message_type() != nullptr) {
      row.type = f->message_type()->name();
    } else if (f->enum_type() != nullptr) {
      row.type = f->enum_type()->name();
    } else {
      row.type = f->type_name();
    }
    if (f->is_repeated()) row.type = "repeated " + row.type;

    if (fs.required()) {
      row.status = "required";
    } else if (fs.has_default_value()) {
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_BOOL) {
        row.status = std::string("default ") + (fs.default_value() != 0 ? "true" : "false");
      } else if (const pb::EnumValueDescriptor* v =
                     f->enum_type() != nullptr
                         ? f->enum_type()->FindValueByNumber(static_cast<int>(fs.default_value()))
                         : nullptr) {
        row.status = "default " + v->name();
      } else {
        row.status = "default " + FormatNumber(fs.default_value());
      }
    } else if (f->real_containing_oneof() != nullptr) {
      row.status = "oneof " + f->real_containing_oneof()->name();
    } else {
      row.status = "optional";
    }

    std::vector<std::string> details;
    if (HasRange(fs)) {
      details.push_back(RangeText(fs));
    } else if (!fs.unit().empty()) {
      details.push_back(fs.unit());
    }
    if (fs.sizes_size() > 0) {
      std::string sizes;
      for (int s : fs.sizes()) sizes += (sizes.empty() ? "" : " or ") + std::to_string(s);
      details.push_back(sizes + " elements");
    }
    if (f->enum_type() != nullptr) details.push_back(EnumNames(f->enum_type(), false, " | "));
    for (const std::string& detail : details) {
      row.detail += (row.detail.empty() ? "" : "; ") + detail;
    }
    rows->push_back(row);
    if (f->message_type() != nullptr) {
      DescribeMessage(f->message_type(),
                      JoinPath(prefix, f->name()) + (f->is_repeated() ? "[]" : ""), rows,
                      depth + 1);
    }
  }
}

}  // namespace

// -----------------------------------------------------------------------------------------------
// Public API.

ConfigError::ConfigError(const std::string& what, std::string source, int line,
                         std::string field_path)
    : std::runtime_error(what),
      source_(std::move(source)),
      line_(line),
      field_path_(std::move(field_path)) {}

Scenario load_scenario_file(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string ext = ToLower(std::filesystem::path(path).extension().string());
  const bool is_json = ext == ".json";
  if (!is_json && ext != ".pbtxt" && ext != ".txtpb" && ext != ".textproto") {
    throw ConfigError(path + ": unknown scenario file extension \"" + ext +
                          "\" (expected .pbtxt, .txtpb, .textproto or .json)",
                      path);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open file", path);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": cannot read file", path);

  Document doc;
  doc.source = path;
  Scenario scenario = is_json ? ParseJson(text.str(), &doc) : ParseText(text.str(), &doc);
  return Finish(std::move(scenario), std::move(doc), overrides);
}

Scenario load_builtin_scenario(std::string_view id, const std::vector<std::string>& overrides) {
  const internal::EmbeddedScenario* embedded = FindBuiltin(id);
  if (embedded == nullptr) ThrowUnknownBuiltin(id);
  Document doc;
  doc.source = "builtin:" + std::string(embedded->id);
  Scenario scenario = ParseText(embedded->text, &doc);
  return Finish(std::move(scenario), std::move(doc), overrides);
}

Scenario load_scenario(std::string_view file_or_id, const std::vector<std::string>& overrides) {
  if (FindBuiltin(file_or_id) != nullptr) return load_builtin_scenario(file_or_id, overrides);
  const std::string path(file_or_id);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw ConfigError("\"" + path + "\" is neither a builtin scenario (" + BuiltinIdList() +
                          ") nor an existing file",
                      path);
  }
  return load_scenario_file(path, overrides);
}

std::vector<std::string> builtin_scenario_ids() {
  std::vector<std::string> ids;
  for (const auto& embedded : internal::EmbeddedScenarios()) ids.emplace_back(embedded.id);
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::string builtin_scenario_text(std::string_view id) {
  const internal::EmbeddedScenario* embedded = FindBuiltin(id);
  if (embedded == nullptr) ThrowUnknownBuiltin(id);
  return std::string(embedded->text);
}

std::string describe_schema() {
  std::vector<SchemaRow> rows;
  DescribeMessage(Scenario::descriptor(), "", &rows, 0);
  size_t path_width = 0;
  size_t type_width = 0;
  size_t status_width = 0;
  for (const SchemaRow& row : rows) {
    path_width = std::max(path_width, row.path.size());
    type_width = std::max(type_width, row.type.size());
    status_width = std::max(status_width, row.status.size());
  }
  const auto pad = [](const std::string& s, size_t width) {
    return s + std::string(width - s.size() + 2, ' ');
  };

  std::string out =
      "Scenario fields (SI units, angles in radians, poses in the local NED plane).\n"
      "Ranges: [a, b] inclusive, (a, b] exclusive at a. Absent optional fields take the\n"
      "listed default; [] marks repeated fields. Fields marked required inside an optional\n"
      "message are required only when that message is given.\n\n";
  for (const SchemaRow& row : rows) {
    std::string line =
        pad(row.path, path_width) + pad(row.type, type_width) +
        (row.detail.empty() ? row.status : pad(row.status, status_width) + row.detail);
    out += "  " + line + "\n";
  }
  out +=
      "\nRules checked after the per-field ranges:\n"
      "  - plant_rate_hz is an integer multiple of control_rate_hz.\n"
      "  - Every gain (Gain3) gives exactly one of diag (3 values) or full (9 values,\n"
      "    row-major); full is symmetric; the matrix is positive definite.\n"
      "  - coordination.gains: kp, kd, l1, l2 always; lambda for feedback STATE; a and b for\n"
      "    scheme VIRTUAL_VEHICLE with feedback OUTPUT.\n"
      "  - coordination.gains.a and .b (virtual vehicle, output feedback) must be diagonal.\n"
      "  - reference.distance_m and every setpoint_changes[].distance_m must be at least\n"
      "    reference.min_separation_m; setpoint changes must be in time order.\n"
      "  - Each leader.plan[] element sets exactly one manoeuvre kind.\n"
      "\nDefaults not expressible per field:\n"
      "  - leader.autopilot absent, or its kp or kd absent: kp diag [0.25, 0.25, 0.25],\n"
      "    kd diag [1, 1, 1].\n"
      "  - Absent optional messages that hold defaulted fields are created (for example\n"
      "    environment, control_model, follower.thrust_limits, leader.initial_velocity).\n"
      "\nOverrides: --set path=value, e.g. reference.distance_m=3,\n"
      "  coordination.gains.kp.diag=[20,50,20], leader.plan[0].sine.speed_m_s=0.2,\n"
      "  coordination.feedback=output (enum names are case-insensitive). [n] with n equal to\n"
      "  the number of elements appends one.\n";
  return out;
}

Eigen::Matrix3d gain_matrix(const Gain3& g) {
  if (g.diag_size() == 3 && g.full_size() == 0) {
    return Eigen::Vector3d(g.diag(0), g.diag(1), g.diag(2)).asDiagonal();
  }
  if (g.full_size() == 9 && g.diag_size() == 0) {
    return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(g.full().data());
  }
  throw ConfigError("a gain needs exactly one of diag (3 values) or full (9 values); got " +
                    std::to_string(g.diag_size()) + " diag and " + std::to_string(g.full_size()) +
                    " full values");
}

}  // namespace alongside::config
