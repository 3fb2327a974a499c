// Loading protobuf text-format files with errors that name file, line, field and reason.
#pragma once

#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace swarm {

// A configuration file is wrong. what() reads "FILE:LINE: FIELD: REASON".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A parsed text-format file that remembers where each field was written, so that checks
// made after parsing can still point at the line.
class TextProtoFile {
 public:
  // Parses `path` into `message`; throws ConfigError on I/O or syntax errors and on unknown
  // fields. `message` must outlive this object.
  static TextProtoFile Load(const std::string& path, google::protobuf::Message* message);
  // Parses text already in memory; `name` stands for the file in messages.
  static TextProtoFile Parse(const std::string& name, const std::string& text,
                             google::protobuf::Message* message);

  // Line (1-based) where the field at `path` ("obstacles[2].size.x") was written; the
  // line of its nearest written ancestor when it was left at its default; 0 if none.
  int LineOf(const std::string& path) const;
  // Throws ConfigError "FILE:LINE: PATH: REASON".
  [[noreturn]] void Fail(const std::string& path, const std::string& reason) const;

  const std::string& name() const { return name_; }

 private:
  TextProtoFile(std::string name, const google::protobuf::Message* message)
      : name_(std::move(name)),
        message_(message),
        tree_(std::make_shared<google::protobuf::TextFormat::ParseInfoTree>()) {}

  std::string name_;
  const google::protobuf::Message* message_;
  std::shared_ptr<google::protobuf::TextFormat::ParseInfoTree> tree_;
};

// Range checks made after parsing, failing with "FILE:LINE: FIELD: REASON" (or
// "WHAT: FIELD: REASON" for a message built in code, with no file).
class FieldChecker {
 public:
  FieldChecker(const TextProtoFile* file, std::string what) : file_(file), what_(std::move(what)) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& reason) const;
  // Both refuse NaN and infinity.
  void Positive(const std::string& path, double v) const;
  void NonNegative(const std::string& path, double v) const;
  void InRange(const std::string& path, double v, double lo, double hi) const;
  // Refuses NaN and infinity in every float and double field set anywhere in `m` (paths
  // under `prefix`): no field of ours means anything by them.
  void AllFinite(const google::protobuf::Message& m, const std::string& prefix = "") const;
  // A number as messages print it.
  static std::string Str(double v);

 private:
  const TextProtoFile* file_;
  std::string what_;
};

// Loads `path` as a `Message` and checks it with `validate(message, &file)`, which throws
// ConfigError naming file, line and field.
template <typename Message>
Message LoadValidated(const std::string& path,
                      void (*validate)(const Message&, const TextProtoFile*)) {
  Message message;
  const TextProtoFile file = TextProtoFile::Load(path, &message);
  validate(message, &file);
  return message;
}

}  // namespace swarm
