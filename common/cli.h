// Command-line reading shared by the tools: one option at a time, values and non-negative
// integers checked, and a usage message with exit code 2 for anything wrong. Every tool
// takes --log-level (handled here) and --help.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/log.h"

namespace swarm {

class Args {
 public:
  Args(int argc, char** argv, const char* program, const char* usage)
      : argc_(argc), argv_(argv), program_(program), usage_(usage) {
    log::Init(program_);  // before any option is read, so that errors are logged
  }

  // Moves to the next option; false when none is left. --help and -h print the usage and
  // exit 0; --log-level LEVEL sets the level of every logger and is skipped.
  bool Next() {
    if (++i_ >= argc_) return false;
    arg_ = argv_[i_];
    if (arg_ == "--help" || arg_ == "-h") {
      std::fputs(usage_, stdout);
      std::exit(0);
    }
    if (arg_ == "--log-level") {
      const std::string name = Value();
      const auto level = log::ParseLevel(name);
      if (!level)
        Usage("--log-level must be one of " + std::string(log::kLevels) + ", not " + name);
      spdlog::set_level(*level);
      return Next();
    }
    return true;
  }
  const std::string& arg() const { return arg_; }
  // The value after the current option.
  std::string Value() {
    if (i_ + 1 >= argc_) Usage(arg_ + " needs a value");
    return argv_[++i_];
  }
  // The value after the current option, as a non-negative integer.
  long long Number() {
    const std::string v = Value();
    char* end = nullptr;
    const long long n = std::strtoll(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || n < 0) Usage(arg_ + ": not a non-negative integer: " + v);
    return n;
  }
  // Logs `error` with the usage text after it, and exits 2.
  [[noreturn]] void Usage(const std::string& error) const {
    spdlog::error("{}\n\n{}", error, usage_);
    std::exit(2);
  }

 private:
  int argc_;
  char** argv_;
  const char* program_;
  const char* usage_;
  int i_ = 0;
  std::string arg_;
};

}  // namespace swarm
