// record::write_csv (common/record/csv.h). Reflection over google::protobuf::DescriptorPool
// + DynamicMessageFactory, so the CSV writer needs no generated code for the channels it
// reads; hand-written CSV quoting because it is ten lines (RFC 4180 sec. 2).

#include "common/record/csv.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/descriptor_database.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include "common/mcap/mcap.h"
#include "common/record/voyage.h"

namespace alongside::record {
namespace {

namespace fs = std::filesystem;
namespace pb = google::protobuf;

constexpr int kMaxDepth = 8;

std::string csv_quote(const std::string& v) {
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string out = "\"";
  for (char c : v) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string hex(const std::string& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (unsigned char c : bytes) {
    out += kDigits[c >> 4];
    out += kDigits[c & 0xF];
  }
  return out;
}

std::string fmt_double(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string fmt_float(float v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  return buf;
}

std::string enum_text(const pb::EnumDescriptor* e, int number) {
  const pb::EnumValueDescriptor* v = e->FindValueByNumber(number);
  return v ? v->name() : std::to_string(number);
}

std::string short_text(const pb::Message& m) {
  std::string out;
  pb::TextFormat::Printer printer;
  printer.SetSingleLineMode(true);
  printer.PrintToString(m, &out);
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

/// One scalar (singular or element `index` of a repeated field) as text.
std::string scalar_text(const pb::Message& m, const pb::FieldDescriptor* f, int index) {
  const pb::Reflection* r = m.GetReflection();
  const bool rep = f->is_repeated();
  switch (f->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return std::to_string(rep ? r->GetRepeatedInt32(m, f, index) : r->GetInt32(m, f));
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return std::to_string(rep ? r->GetRepeatedInt64(m, f, index) : r->GetInt64(m, f));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return std::to_string(rep ? r->GetRepeatedUInt32(m, f, index) : r->GetUInt32(m, f));
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return std::to_string(rep ? r->GetRepeatedUInt64(m, f, index) : r->GetUInt64(m, f));
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return fmt_double(rep ? r->GetRepeatedDouble(m, f, index) : r->GetDouble(m, f));
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return fmt_float(rep ? r->GetRepeatedFloat(m, f, index) : r->GetFloat(m, f));
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      return (rep ? r->GetRepeatedBool(m, f, index) : r->GetBool(m, f)) ? "true" : "false";
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      return enum_text(f->enum_type(),
                       rep ? r->GetRepeatedEnumValue(m, f, index) : r->GetEnumValue(m, f));
    case pb::FieldDescriptor::CPPTYPE_STRING: {
      std::string s = rep ? r->GetRepeatedString(m, f, index) : r->GetString(m, f);
      return f->type() == pb::FieldDescriptor::TYPE_BYTES ? hex(s) : s;
    }
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      return short_text(rep ? r->GetRepeatedMessage(m, f, index) : r->GetMessage(m, f));
  }
  return {};
}

/// The flattened columns of a message type: each leaf is a path of fields from the root.
struct Column {
  std::string name;
  std::vector<const pb::FieldDescriptor*> path;
};

void add_columns(const pb::Descriptor* d, const std::string& prefix,
                 std::vector<const pb::FieldDescriptor*>& path, int depth,
                 std::vector<Column>& out) {
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    path.push_back(f);
    const std::string name = prefix + f->name();
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE && !f->is_repeated() &&
        depth < kMaxDepth) {
      add_columns(f->message_type(), name + ".", path, depth + 1, out);
    } else {
      out.push_back({name, path});
    }
    path.pop_back();
  }
}

std::string cell(const pb::Message& root, const Column& c) {
  const pb::Message* m = &root;
  for (std::size_t i = 0; i + 1 < c.path.size(); ++i) {
    const pb::Reflection* r = m->GetReflection();
    if (!r->HasField(*m, c.path[i])) return {};  // absent nested message: empty cells
    m = &r->GetMessage(*m, c.path[i]);
  }
  const pb::FieldDescriptor* f = c.path.back();
  if (!f->is_repeated()) {
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE &&
        !m->GetReflection()->HasField(*m, f)) {
      return {};
    }
    return scalar_text(*m, f, 0);
  }
  std::string out;
  const int n = m->GetReflection()->FieldSize(*m, f);
  for (int i = 0; i < n; ++i) {
    if (i > 0) out += ';';
    out += scalar_text(*m, f, i);
  }
  return out;
}

std::string file_stem(const std::string& topic) {
  std::string s;
  for (char c : topic) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    s += ok ? c : '_';
  }
  const std::size_t first = s.find_first_not_of('_');
  s = first == std::string::npos ? std::string() : s.substr(first);
  if (s.empty() || s == "." || s == "..") s = "channel";
  return s;
}

/// One open CSV: the channel's message type and the output stream.
struct Sink {
  std::unique_ptr<pb::SimpleDescriptorDatabase> database;
  std::unique_ptr<pb::DescriptorPool> pool;
  std::unique_ptr<pb::DynamicMessageFactory> factory;
  const pb::Message* prototype = nullptr;
  std::vector<Column> columns;
  std::string path;
  std::ofstream out;
  std::uint64_t parse_failures = 0;
  std::string first_failure;
};

class CsvWriter {
 public:
  CsvWriter(std::string out_dir, std::vector<std::string>* notes)
      : out_dir_(std::move(out_dir)), notes_(notes) {}

  void read_file(const std::string& file) {
    mcap::Reader reader(file);
    file_ = file;
    schemas_.clear();
    mcap::Handlers h;
    h.on_schema = [this](const mcap::Schema& s) { schemas_[s.id] = s; };
    h.on_channel = [this](const mcap::Channel& c) { on_channel(c); };
    h.on_message = [this](const mcap::MessageView& m) { on_message(m); };
    const mcap::ReadResult r = reader.read(h);
    for (const mcap::Problem& p : r.problems) {
      note(file + ": offset " + std::to_string(p.offset) + ": " + p.reason);
    }
  }

  std::vector<std::string> finish() {
    std::vector<std::string> files;
    for (auto& [id, sink] : sinks_) {
      if (!sink) continue;
      sink->out.flush();
      if (!sink->out) throw std::runtime_error("csv: write failed file=" + sink->path);
      sink->out.close();
      if (sink->parse_failures > 0) {
        note(sink->first_failure +
             (sink->parse_failures > 1
                  ? " (and " + std::to_string(sink->parse_failures - 1) + " more on this channel)"
                  : std::string()));
      }
      files.push_back(sink->path);
    }
    return files;
  }

 private:
  void note(std::string s) {
    if (notes_ != nullptr && said_.insert(s).second) notes_->push_back(std::move(s));
  }

  void on_channel(const mcap::Channel& c) {
    if (sinks_.count(c.id) != 0) return;  // re-declared by a later file of a rotated set
    const std::string what = file_ + ": channel " + std::to_string(c.id) + " topic " + c.topic;
    const auto s = schemas_.find(c.schema_id);
    if (c.message_encoding != "protobuf" || s == schemas_.end() ||
        s->second.encoding != "protobuf") {
      note(what + ": not a protobuf channel (message encoding \"" + c.message_encoding +
           "\"), skipped");
      sinks_[c.id] = nullptr;
      return;
    }
    auto sink = std::make_unique<Sink>();
    pb::FileDescriptorSet set;
    if (!set.ParseFromString(s->second.data)) {
      note(what + " schema " + s->second.name +
           ": schema data is not a FileDescriptorSet, skipped");
      sinks_[c.id] = nullptr;
      return;
    }
    sink->database = std::make_unique<pb::SimpleDescriptorDatabase>();
    for (const pb::FileDescriptorProto& f : set.file()) sink->database->Add(f);
    sink->pool = std::make_unique<pb::DescriptorPool>(sink->database.get());
    const pb::Descriptor* d = sink->pool->FindMessageTypeByName(s->second.name);
    if (d == nullptr) {
      note(what + " schema " + s->second.name +
           ": message type not in its FileDescriptorSet "
           "(or the set does not build), skipped");
      sinks_[c.id] = nullptr;
      return;
    }
    sink->factory = std::make_unique<pb::DynamicMessageFactory>(sink->pool.get());
    sink->prototype = sink->factory->GetPrototype(d);
    std::vector<const pb::FieldDescriptor*> path;
    add_columns(d, "", path, 0, sink->columns);

    std::string stem = file_stem(c.topic);
    if (!used_.insert(stem).second) {
      stem += "_" + std::to_string(c.id);
      used_.insert(stem);
    }
    sink->path = (fs::path(out_dir_) / (stem + ".csv")).string();
    sink->out.open(sink->path, std::ios::binary | std::ios::trunc);
    if (!sink->out) throw std::runtime_error("csv: cannot create file=" + sink->path);
    sink->out << "log_time_ns,publish_time_ns,sequence";
    for (const Column& col : sink->columns) sink->out << ',' << csv_quote(col.name);
    sink->out << "\r\n";
    sinks_[c.id] = std::move(sink);
  }

  void on_message(const mcap::MessageView& m) {
    const auto it = sinks_.find(m.channel_id);
    if (it == sinks_.end() || !it->second) return;
    Sink& sink = *it->second;
    std::unique_ptr<pb::Message> msg(sink.prototype->New());
    if (!msg->ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) {
      if (sink.parse_failures++ == 0) {
        sink.first_failure = file_ + ": offset " + std::to_string(m.offset) + ": channel " +
                             std::to_string(m.channel_id) + " sequence " +
                             std::to_string(m.sequence) + ": does not parse as " +
                             sink.prototype->GetDescriptor()->full_name() + ", row skipped";
      }
      return;
    }
    sink.out << m.log_time_ns << ',' << m.publish_time_ns << ',' << m.sequence;
    for (const Column& col : sink.columns) sink.out << ',' << csv_quote(cell(*msg, col));
    sink.out << "\r\n";
    if (!sink.out) throw std::runtime_error("csv: write failed file=" + sink.path);
  }

  std::string out_dir_;
  std::vector<std::string>* notes_;
  std::string file_;
  std::map<std::uint16_t, mcap::Schema> schemas_;
  std::map<std::uint16_t, std::unique_ptr<Sink>> sinks_;
  std::set<std::string> used_;
  std::set<std::string> said_;
};

}  // namespace

std::vector<std::string> write_csv(const std::string& log_path, const std::string& out_dir,
                                   std::vector<std::string>* notes) {
  const std::vector<std::string> files = log_files(log_path);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("csv: cannot create directory " + out_dir + ": " + ec.message());
  CsvWriter writer(out_dir, notes);
  for (const std::string& f : files) writer.read_file(f);
  return writer.finish();
}

}  // namespace alongside::record
