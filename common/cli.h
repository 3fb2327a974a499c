// Command-line reading shared by the tools: one option at a time, values and non-negative
// integers checked, and a usage message with exit code 2 for anything wrong.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

namespace swarm {

class Args {
 public:
  Args(int argc, char** argv, const char* program, const char* usage)
      : argc_(argc), argv_(argv), program_(program), usage_(usage) {}

  // Moves to the next option; false when none is left. --help and -h print the usage and
  // exit 0.
  bool Next() {
    if (++i_ >= argc_) return false;
    arg_ = argv_[i_];
    if (arg_ == "--help" || arg_ == "-h") {
      std::fputs(usage_, stdout);
      std::exit(0);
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
  [[noreturn]] void Usage(const std::string& error) const {
    std::fprintf(stderr, "%s: %s\n\n%s", program_, error.c_str(), usage_);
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
