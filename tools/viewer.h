// The replay viewer: one self-contained HTML page (tools/viewer.html, with three.js from
// Debian's libjs-three and the replay inlined) that plays a replay in 3D in a browser, from
// disk, with no server and no network (docs/viewer.md).
#pragma once

#include <string>

#include "idl/replay.pb.h"

namespace swarm {

// Where three.min.js and examples/js/controls/OrbitControls.js are read from: $SWARM_THREE_JS
// when set, else Debian's /usr/share/javascript/three.
std::string ThreeJsDir();

// The page for `replay`. Throws std::runtime_error naming the problem when three.js cannot be
// read or an episode's frames disagree on how many agents, targets or moving obstacles it has.
std::string ViewerPage(const Replay& replay);

// Writes ViewerPage(replay) to `path` (atomically); false, with an error logged, when it fails.
bool WriteViewer(const Replay& replay, const std::string& path);

}  // namespace swarm
