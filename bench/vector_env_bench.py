#!/usr/bin/env python3
"""vector_env_bench: agent-steps/s of swarm.VectorEnv stepped from Python against the same
WorldBatch stepped from C++ (tests/python/python_reference --time), and their ratio
(docs/python.md; target >= 0.9).

Both step the same scenario, worlds and seed with the same actions, recorded once from the
scripted controller, so both simulate the very same trajectory (bit-identical, as
tests/python checks). Each figure times the step calls alone; the best of --repeats runs,
the two sides alternating.

  bench/vector_env_bench.py [--build build] [--scenario FILE] [--envs 4] [--steps 3000]
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--build", default=str(ROOT / "build"), help="the build directory")
    p.add_argument("--scenario", default=str(ROOT / "scenarios" / "exp1a_formation.pbtxt"))
    p.add_argument("--envs", type=int, default=4, help="worlds (default 4, as ppo_fast trains)")
    p.add_argument("--steps", type=int, default=3000, help="batch steps per run")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--min-ratio", type=float, default=0.0,
                   help="exit 1 when Python/C++ is below this (0: never)")
    return p.parse_args()


def main():
    o = parse()
    sys.path.insert(0, os.path.join(o.build, "python"))
    import numpy as np
    import swarm

    reference = pathlib.Path(o.build) / "tests" / "python" / "python_reference"
    env = swarm.VectorEnv(o.scenario, o.envs, o.seed)
    controller = swarm.Controller(env)
    actions = np.empty((o.steps, env.num_agents, 3), np.float32)
    for t in range(o.steps):
        actions[t] = controller.act()
        env.step(actions[t])

    def cpp(path):
        out = subprocess.run([str(reference), o.scenario, str(o.envs), str(o.seed), str(o.steps),
                              "--time", "--actions", path], check=True, capture_output=True,
                             text=True).stdout
        return float(out.split()[1])

    def python():
        env = swarm.VectorEnv(o.scenario, o.envs, o.seed)
        step = env.step
        start = time.perf_counter()
        for t in range(o.steps):
            step(actions[t])
        return env.num_agents * o.steps / (time.perf_counter() - start)

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "actions.bin")
        actions.tofile(path)
        cpp_rates, py_rates = [], []
        for _ in range(o.repeats):
            cpp_rates.append(cpp(path))
            py_rates.append(python())
    best_cpp, best_py = max(cpp_rates), max(py_rates)
    ratio = best_py / best_cpp
    load = os.getloadavg()[0]
    print(f"vector_env_bench: {pathlib.Path(o.scenario).name}, {o.envs} worlds x "
          f"{env.agents_per_world} agents, {o.steps} steps, best of {o.repeats}, load {load:.2f}")
    print(f"  C++ WorldBatch.Step       {best_cpp:12,.0f} agent-steps/s  (runs: "
          + ", ".join(f"{r:,.0f}" for r in cpp_rates) + ")")
    print(f"  Python VectorEnv.step     {best_py:12,.0f} agent-steps/s  (runs: "
          + ", ".join(f"{r:,.0f}" for r in py_rates) + ")")
    print(f"  ratio Python / C++        {ratio:.3f}  (target >= 0.9)")
    return 1 if ratio < o.min_ratio else 0


if __name__ == "__main__":
    sys.exit(main())
