#include "tools/viewer.h"

#include <cmath>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"
#include "common/json.h"
#include "common/log.h"

namespace swarm {

extern const char* const kViewerPage;  // tools/viewer.html, generated into viewer_page.cpp

namespace {

constexpr uintmax_t kMaxScriptBytes = uintmax_t{16} << 20;

std::string Base64(const void* data, size_t size) {
  static constexpr char kDigits[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* b = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (size_t i = 0; i < size; i += 3) {
    const uint32_t v = (uint32_t{b[i]} << 16) | (i + 1 < size ? uint32_t{b[i + 1]} << 8 : 0) |
                       (i + 2 < size ? b[i + 2] : 0);
    out += kDigits[v >> 18];
    out += kDigits[(v >> 12) & 63];
    out += i + 1 < size ? kDigits[(v >> 6) & 63] : '=';
    out += i + 2 < size ? kDigits[v & 63] : '=';
  }
  return out;
}

// A little-endian typed array for the page (atob, then Float32Array or Int32Array over it).
template <class T>
std::string Base64Of(const std::vector<T>& values) {
  return '"' + Base64(values.data(), values.size() * sizeof(T)) + '"';
}

std::string ReadScript(const std::string& name) {
  const std::string path = ThreeJsDir() + "/" + name;
  std::string bytes;
  if (const std::string error = ReadRegularFile(path, kMaxScriptBytes, &bytes); !error.empty())
    throw std::runtime_error(error +
                             " (three.js for the viewer: ./swarm setup installs "
                             "libjs-three; SWARM_THREE_JS names another folder)");
  if (bytes.find("</script") != std::string::npos)
    throw std::runtime_error(path + " holds \"</script\": it cannot be inlined in the page");
  return bytes;
}

std::string Vec(const Vec3& v) { return fmt::format("[{},{},{}]", v.x(), v.y(), v.z()); }

// One episode as the page reads it: counts, obstacles, and one typed array per field with
// every frame's values in a row.
std::string EpisodeJson(const ReplayEpisode& ep) {
  const int frames = ep.frames_size();
  if (frames == 0) throw std::runtime_error(fmt::format("episode {} has no frame", ep.episode()));
  const int n = frames > 0 ? ep.frames(0).agents_size() / 3 : 0;
  const int t = frames > 0 ? ep.frames(0).targets_size() / 3 : 0;
  const int m = frames > 0 ? ep.frames(0).moving_obstacles_size() / 3 : 0;
  std::vector<int32_t> step, cluster, inactive_targets, inactive_obstacles;
  std::vector<float> agents, targets, moving, surround;
  for (int i = 0; i < frames; ++i) {
    const ReplayFrame& f = ep.frames(i);
    if (f.agents_size() != 3 * n || f.targets_size() != 3 * t ||
        f.moving_obstacles_size() != 3 * m || (f.cluster_size() != 0 && f.cluster_size() != n))
      throw std::runtime_error(fmt::format(
          "episode {} frame {} (step {}) has {} agent, {} target, {} moving-obstacle and {} "
          "cluster values; its first frame has {}, {}, {} and {}",
          ep.episode(), i, f.step(), f.agents_size(), f.targets_size(), f.moving_obstacles_size(),
          f.cluster_size(), 3 * n, 3 * t, 3 * m, n));
    step.push_back(f.step());
    agents.insert(agents.end(), f.agents().begin(), f.agents().end());
    targets.insert(targets.end(), f.targets().begin(), f.targets().end());
    moving.insert(moving.end(), f.moving_obstacles().begin(), f.moving_obstacles().end());
    for (int a = 0; a < n; ++a) cluster.push_back(f.cluster_size() == n ? f.cluster(a) : -1);
    surround.push_back(f.has_surround() ? f.surround() : NAN);
    for (int j : f.inactive_targets()) inactive_targets.insert(inactive_targets.end(), {i, j});
    for (int j : f.inactive_obstacles())
      inactive_obstacles.insert(inactive_obstacles.end(), {i, j});
  }
  std::string obstacles;
  for (const ReplayObstacle& o : ep.obstacles())
    obstacles += fmt::format("{}{{\"shape\":{},\"center\":{},\"size\":{},\"moving\":{}}}",
                             obstacles.empty() ? "" : ",", static_cast<int>(o.shape()),
                             Vec(o.center()), Vec(o.size()), o.moving());
  return fmt::format(
      "{{\"episode\":{},\"frames\":{},\"agents_per_frame\":{},\"targets_per_frame\":{},"
      "\"moving_per_frame\":{},\"obstacles\":[{}],\"step\":{},\"agents\":{},\"targets\":{},"
      "\"moving\":{},\"cluster\":{},\"surround\":{},\"inactive_targets\":{},"
      "\"inactive_obstacles\":{}}}",
      ep.episode(), frames, n, t, m, obstacles, Base64Of(step), Base64Of(agents), Base64Of(targets),
      Base64Of(moving), Base64Of(cluster), Base64Of(surround), Base64Of(inactive_targets),
      Base64Of(inactive_obstacles));
}

std::string ReplayJson(const Replay& replay) {
  const Scenario& s = replay.scenario();
  std::string episodes;
  for (const ReplayEpisode& ep : replay.episodes()) {
    if (!episodes.empty()) episodes += ',';
    episodes += EpisodeJson(ep);
  }
  return fmt::format(
      "{{\"scenario\":{{\"name\":{},\"arena\":{},\"comm_radius\":{},\"agent_radius\":{},"
      "\"time_step\":{},\"max_step\":{}}},\"episodes\":[{}]}}",
      JsonString(s.name()), s.arena_size(), s.sensing().comm_radius(), s.agents().radius(),
      s.physics().time_step(), s.agents().max_speed() * s.physics().time_step(), episodes);
}

}  // namespace

std::string ThreeJsDir() {
  const char* dir = std::getenv("SWARM_THREE_JS");
  return dir != nullptr && *dir != '\0' ? dir : "/usr/share/javascript/three";
}

std::string ViewerPage(const Replay& replay) {
  if (replay.episodes_size() == 0) throw std::runtime_error("the replay holds no episode");
  std::string title = replay.scenario().name();
  for (char& c : title)
    if (c == '<' || c == '>' || c == '&') c = ' ';
  const std::map<std::string, std::string> parts = {
      {"@TITLE@", title + " (swarm replay)"},
      {"@THREE@", ReadScript("three.min.js")},
      {"@ORBIT@", ReadScript("examples/js/controls/OrbitControls.js")},
      {"@DATA@", ReplayJson(replay)}};
  // Each placeholder in the template is replaced once; what goes in is not scanned again.
  const std::string_view page = kViewerPage;
  std::string out;
  size_t at = 0;
  while (at < page.size()) {
    const size_t next = page.find('@', at);
    if (next == std::string_view::npos) break;
    out.append(page.substr(at, next - at));
    at = next + 1;
    for (const auto& [key, value] : parts)
      if (page.substr(next, key.size()) == key) {
        out += value;
        at = next + key.size();
        break;
      }
    if (at == next + 1) out += '@';
  }
  out.append(page.substr(std::min(at, page.size())));
  return out;
}

bool WriteViewer(const Replay& replay, const std::string& path) {
  std::string page;
  try {
    page = ViewerPage(replay);
  } catch (const std::runtime_error& e) {
    spdlog::error("cannot write the viewer {}: {}", path, e.what());
    return false;
  }
  return WriteFileAtomicallyOrLog(path, page);
}

}  // namespace swarm
