// JSON text the tools write by hand (swarm_eval's eval.json, the viewer's inlined replay).
#pragma once

#include <string>
#include <string_view>

namespace swarm {

// `s` as a JSON string, quotes included. Control characters, and also <, > and &, are \u
// escapes, so that the text is safe inside an HTML <script> too (no "</").
inline std::string JsonString(std::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || c == '<' || c == '>' || c == '&') {
      out += "\\u00";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    } else {
      out += c;
    }
  }
  return out + '"';
}

}  // namespace swarm
