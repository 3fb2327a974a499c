"""Checks a headless-Chromium screenshot of the replay viewer (viewer_test.sh) against the
replay's frame: every agent in its sub-swarm's colour where its position projects, both
targets in theirs, the links of each sub-swarm drawn between its agents, nothing drawn where
the replay has nothing, and no console message but the viewer's own.

The top camera shows the arena's x-y square centred, min(width, height) / arena pixels per
unit, y up (tools/viewer.html, resize()). Sub-swarms are the components of the replay's
communication graph (its `edges`), numbered by their lowest agent index; component k takes
the page's palette colour k.
"""
import argparse
import json
import math
import re
import sys

from PIL import Image


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def rgb(c):
    return ((c >> 16) & 255, (c >> 8) & 255, c & 255)


def components(n, edges):
    parent = list(range(n))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in edges:
        parent[find(a)] = find(b)
    label, out = {}, []
    for a in range(n):
        out.append(label.setdefault(find(a), len(label)))
    return out, len(label)


def console(log_path):
    """The viewer's last report, after failing on any other console message."""
    report = None
    for line in open(log_path, errors="replace"):
        if ":CONSOLE" not in line:
            continue
        m = re.search(r'"VIEWER (\{.*\})", source', line)
        if m is None:
            fail("console message from the page: " + line.strip())
        report = json.loads(m.group(1))
    if report is None:
        fail("the page logged no VIEWER report (did it run?)")
    return report


class Screen:
    """The screenshot, read through the page's top camera and colours."""

    def __init__(self, png, report, arena, targets):
        self.img = Image.open(png).convert("RGB")
        self.w, self.h = self.img.size
        if report["canvas"][2:] != [self.w, self.h]:
            fail(f"the canvas {report['canvas']} is not the screenshot's {self.w}x{self.h}")
        self.arena, self.scale = arena, min(self.w, self.h) / arena
        self.covered = [report["panel"], report["bar"]]
        palette = [rgb(c) for c in report["palette"]]
        background = rgb(report["background"])
        self.classes = {f"sub-swarm {k + 1}": c for k, c in enumerate(palette)}
        self.classes["target"] = rgb(report["target"])
        self.classes["background"] = background
        # What else the page draws: faded trails, the grey grid and arena edges.
        for k, c in enumerate(palette):
            self.classes[f"trail {k + 1}"] = tuple(round(0.4 * a + 0.6 * b)
                                                   for a, b in zip(c, background))
        for g in (0xd0d0d0, 0xe4e4e4, 0xc0c0c0):
            self.classes[f"grey {g:x}"] = rgb(g)
        self.targets = [self.project(p) for p in targets]
        self.target_px = 1.6 * self.scale  # a target sphere (radius 1 here) with a margin

    def project(self, p):
        A = self.arena
        return (self.w / 2 + (p[0] - A / 2) * self.scale, self.h / 2 - (p[1] - A / 2) * self.scale)

    def visible(self, x, y, margin=6):
        if not (margin <= x < self.w - margin and margin <= y < self.h - margin):
            return False
        return not any(bx - margin <= x <= bx + bw + margin and by - margin <= y <= by + bh + margin
                       for bx, by, bw, bh in self.covered)

    def under_target(self, x, y):
        return any(math.hypot(x - tx, y - ty) < self.target_px for tx, ty in self.targets)

    def kind(self, x, y):
        """The colour drawn nearest to the pixel's."""
        p = self.img.getpixel((int(x), int(y)))
        return min(self.classes,
                   key=lambda k: sum((a - b) ** 2 for a, b in zip(p, self.classes[k])))


def check_metrics(report, frame, count, step):
    """The page's step, component count and surround fraction are the replay's."""
    if report["step"] != step:
        fail(f"the page shows step {report['step']}, asked for {step}")
    if report["components"] != count:
        fail(f"the page counts {report['components']} components, the replay's links {count}")
    if abs(report["surround"] - frame["surround"]) > 1e-6:
        fail(f"the page's surround {report['surround']} is not the replay's {frame['surround']}")
    if count < 2:
        fail(f"the replay has {count} component at step {step}; the test needs two")


def check_agents(screen, agents, comp, agent_radius):
    """A disc where each agent projects is its sub-swarm's colour: the centre and four points
    half a radius from it (a one-pixel link through the centre is not a sphere)."""
    r = 0.5 * agent_radius * screen.scale
    checked = wrong = 0
    for a, p in enumerate(agents):
        x, y = screen.project(p)
        if not screen.visible(x, y) or screen.under_target(x, y):
            continue
        checked += 1
        want = f"sub-swarm {comp[a] + 1}"
        seen = [screen.kind(x + dx, y + dy) for dx, dy in ((0, 0), (r, 0), (-r, 0), (0, r), (0, -r))]
        if any(k != want for k in seen):
            wrong += 1
            print(f"agent {a} at {p} -> pixel ({x:.0f}, {y:.0f}) is {', '.join(seen)}, want {want}")
    print(f"agents: {checked - wrong} of {checked} checked in their sub-swarm's colour "
          f"({len(agents) - checked} under a target or a box)")
    if checked < len(agents) // 2 or wrong:
        fail(f"{wrong} agents of {checked} checked are not where the replay puts them")


def check_targets(screen, targets):
    for j, p in enumerate(targets):
        x, y = screen.project(p)
        if screen.visible(x, y) and screen.kind(x, y) != "target":
            fail(f"target {j} at {p} -> pixel ({x:.0f}, {y:.0f}) is {screen.kind(x, y)}")
    print(f"targets: {len(targets)} in the target colour")


def check_links(screen, agents, edges, comp, count):
    """The midpoint of each link (or a pixel next to it) is its sub-swarm's colour."""
    per = {}
    for a, b in edges:
        x, y = screen.project([(agents[a][i] + agents[b][i]) / 2 for i in range(2)])
        if not screen.visible(x, y) or screen.under_target(x, y):
            continue
        want = f"sub-swarm {comp[a] + 1}"
        hit = any(screen.kind(x + dx, y + dy) == want for dx in (-1, 0, 1) for dy in (-1, 0, 1))
        seen, total = per.get(comp[a], (0, 0))
        per[comp[a]] = (seen + hit, total + 1)
    for k in range(count):
        seen, total = per.get(k, (0, 0))
        print(f"sub-swarm {k + 1}: {seen} of {total} links checked drawn")
        if total < 5 or seen < 0.95 * total:
            fail(f"sub-swarm {k + 1}: {seen} of {total} links drawn at their midpoints")


def distance_to_segment(q, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    u = 0 if dx == dy == 0 else max(0, min(1, ((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) /
                                          (dx * dx + dy * dy)))
    return math.hypot(q[0] - a[0] - u * dx, q[1] - a[1] - u * dy)


def check_empty(screen, agents, targets, edges, steps=40):
    """Points of the arena 2 units from every agent and target and 1 from every link are the
    background, the grid or a trail, never an agent's or a target's colour."""
    empty = 0
    for i in range(steps + 1):
        for j in range(steps + 1):
            q = (screen.arena * i / steps, screen.arena * j / steps)
            x, y = screen.project(q)
            if not screen.visible(x, y, margin=2):
                continue
            if any(math.hypot(q[0] - p[0], q[1] - p[1]) < 2 for p in agents + targets):
                continue
            if any(distance_to_segment(q, agents[a], agents[b]) < 1 for a, b in edges):
                continue
            got = screen.kind(x, y)
            if got.startswith("sub-swarm") or got == "target":
                fail(f"({q[0]:.1f}, {q[1]:.1f}) -> pixel ({x:.0f}, {y:.0f}) is {got}; "
                     "the replay has nothing there")
            empty += 1
    print(f"empty: {empty} points away from everything are background, grid or trail")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--png", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--frame", required=True)
    ap.add_argument("--arena", type=float, required=True)
    ap.add_argument("--step", type=int, required=True)
    ap.add_argument("--agent-radius", type=float, default=0.5)
    args = ap.parse_args()
    report = console(args.log)
    frame = json.load(open(args.frame))
    p, t, e = frame["agents"], frame["targets"], frame["edges"]
    agents = [p[i:i + 3] for i in range(0, len(p), 3)]
    targets = [t[i:i + 3] for i in range(0, len(t), 3)]
    edges = [(e[i], e[i + 1]) for i in range(0, len(e), 2)]
    comp, count = components(len(agents), edges)
    check_metrics(report, frame, count, args.step)
    screen = Screen(args.png, report, args.arena, targets)
    check_agents(screen, agents, comp, args.agent_radius)
    check_targets(screen, targets)
    check_links(screen, agents, edges, comp, count)
    check_empty(screen, agents, targets, edges)
    print("viewer check passed")


if __name__ == "__main__":
    main()
