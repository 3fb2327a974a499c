#include "common/text_proto.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

namespace swarm {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::TextFormat;

class FirstError : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, google::protobuf::io::ColumnNumber column,
                const std::string& message) override {
    if (!has_error) {
      has_error = true;
      this->line = line + 1;
      this->column = column + 1;
      this->message = message;
    }
  }
  bool has_error = false;
  int line = 0, column = 0;
  std::string message;
};

}  // namespace

TextProtoFile TextProtoFile::Load(const std::string& path, google::protobuf::Message* message) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ":0: cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return Parse(path, text.str(), message);
}

TextProtoFile TextProtoFile::Parse(const std::string& name, const std::string& text,
                                   google::protobuf::Message* message) {
  TextProtoFile file(name, message);
  FirstError errors;
  TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(file.tree_.get());
  if (!parser.ParseFromString(text, message)) {
    std::ostringstream what;
    what << name << ":" << errors.line << ":" << errors.column << ": "
         << (errors.has_error ? errors.message : "parse error");
    throw ConfigError(what.str());
  }
  return file;
}

int TextProtoFile::LineOf(const std::string& path) const {
  const TextFormat::ParseInfoTree* tree = tree_.get();
  const Descriptor* type = message_->GetDescriptor();
  int line = 0;
  std::istringstream parts(path);
  std::string part;
  while (tree != nullptr && type != nullptr && std::getline(parts, part, '.')) {
    int index = -1;
    const size_t bracket = part.find('[');
    if (bracket != std::string::npos) {
      index = std::stoi(part.substr(bracket + 1));
      part = part.substr(0, bracket);
    }
    const FieldDescriptor* field = type->FindFieldByName(part);
    if (field == nullptr) break;
    // A repeated field named without an index points at its first value.
    if (field->is_repeated() && index < 0) index = 0;
    const auto location = tree->GetLocation(field, index);
    if (location.line < 0) break;
    line = location.line + 1;
    if (field->type() != FieldDescriptor::TYPE_MESSAGE) break;
    tree = tree->GetTreeForNested(field, index);
    type = field->message_type();
  }
  return line;
}

void TextProtoFile::Fail(const std::string& path, const std::string& reason) const {
  throw ConfigError(name_ + ":" + std::to_string(LineOf(path)) + ": " + path + ": " + reason);
}

void FieldChecker::Fail(const std::string& path, const std::string& reason) const {
  if (file_ != nullptr) file_->Fail(path, reason);
  throw ConfigError(what_ + ": " + path + ": " + reason);
}

// Infinity fails as NaN does: no field means "unlimited" by it, and an infinite size, speed
// or force reaches integer casts and loops that never end.
void FieldChecker::Positive(const std::string& path, double v) const {
  if (!(v > 0 && std::isfinite(v))) Fail(path, "must be > 0 and finite (got " + Str(v) + ")");
}

void FieldChecker::NonNegative(const std::string& path, double v) const {
  if (!(v >= 0 && std::isfinite(v))) Fail(path, "must be >= 0 and finite (got " + Str(v) + ")");
}

void FieldChecker::InRange(const std::string& path, double v, double lo, double hi) const {
  if (!(v >= lo && v <= hi))
    Fail(path, "must be in [" + Str(lo) + ", " + Str(hi) + "] (got " + Str(v) + ")");
}

void FieldChecker::AllFinite(const google::protobuf::Message& m, const std::string& prefix) const {
  const google::protobuf::Reflection* r = m.GetReflection();
  std::vector<const FieldDescriptor*> fields;
  r->ListFields(m, &fields);
  for (const FieldDescriptor* f : fields) {
    const std::string name = prefix + f->name();
    const int n = f->is_repeated() ? r->FieldSize(m, f) : 1;
    for (int i = 0; i < n; ++i) {
      const std::string path = f->is_repeated() ? name + "[" + std::to_string(i) + "]" : name;
      double v = 0;
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_FLOAT:
          v = f->is_repeated() ? r->GetRepeatedFloat(m, f, i) : r->GetFloat(m, f);
          break;
        case FieldDescriptor::CPPTYPE_DOUBLE:
          v = f->is_repeated() ? r->GetRepeatedDouble(m, f, i) : r->GetDouble(m, f);
          break;
        case FieldDescriptor::CPPTYPE_MESSAGE:
          AllFinite(f->is_repeated() ? r->GetRepeatedMessage(m, f, i) : r->GetMessage(m, f),
                    path + ".");
          continue;
        default:
          continue;
      }
      if (!std::isfinite(v)) Fail(path, "must be finite (got " + Str(v) + ")");
    }
  }
}

std::string FieldChecker::Str(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace swarm
