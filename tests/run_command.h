// Runs a program the way the tests of real binaries do (swarm_sim, swarm_eval, swarm_export):
// through the shell, its standard output and error captured together.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace swarm::test {

// Runs `command` with `sh -c`; its exit status (128 + the signal when a signal ended it, -1
// when it could not start), and what it printed on stdout and stderr into *output.
inline int RunCommand(const std::string& command, std::string* output) {
  output->clear();
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[4096];
  for (size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) output->append(buffer, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace swarm::test
