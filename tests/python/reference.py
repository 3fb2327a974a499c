"""What the tests share: the tree's paths and python_reference, the C++ WorldBatch run."""

import os
import pathlib
import subprocess
import tempfile

import numpy as np

SOURCE = pathlib.Path(os.environ.get("SWARM_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
BINARY = pathlib.Path(os.environ.get("SWARM_BINARY_DIR", SOURCE / "build"))
SCENARIOS = SOURCE / "scenarios"
EXP1A = SCENARIOS / "exp1a_formation.pbtxt"


def short_episodes(directory, episode_steps, source=EXP1A):
    """`source` with `episode_steps` per episode, written into `directory`: so that a run of
    900 steps crosses resets."""
    path = pathlib.Path(directory) / f"{source.stem}_{episode_steps}.pbtxt"
    path.write_text(source.read_text() + f"\nepisode_steps: {episode_steps}\n")
    return path


class Trace:
    """python_reference's OUT file: the observations after construction, then per step the
    actions, observations, rewards, dones and final observations, as NumPy arrays."""

    def __init__(self, path, steps):
        raw = np.fromfile(path, dtype=np.uint8)
        self.num_envs, self.agents, self.obs_size = raw[:12].view(np.int32)
        n, o, e = self.agents * self.num_envs, self.obs_size, self.num_envs
        self.initial = raw[12 : 12 + 4 * n * o].view(np.float32).reshape(n, o)
        step_bytes = 4 * (n * 3 + n * o + n) + e + 4 * n * o
        body = raw[12 + 4 * n * o :]
        if body.size != steps * step_bytes:
            raise ValueError(f"{path}: {body.size} bytes, not {steps} steps of {step_bytes}")
        self.steps = []
        for t in range(steps):
            b = body[t * step_bytes : (t + 1) * step_bytes]
            fields, at = {}, 0
            for name, count, dtype in (("actions", n * 3, np.float32), ("obs", n * o, np.float32),
                                       ("rewards", n, np.float32), ("dones", e, np.uint8),
                                       ("final_obs", n * o, np.float32)):
                size = count * np.dtype(dtype).itemsize
                fields[name] = b[at : at + size].view(dtype)
                at += size
            self.steps.append(fields)


def run_reference(scenario, num_envs, seed, steps, actions=None, policy=None, time=False):
    """Runs python_reference: a Trace, or with time=True its agent-steps/s. `actions`: an
    array (steps, agents, 3) float32 it replays; otherwise the scripted controller, or the
    checkpoint `policy`, fly."""
    exe = BINARY / "tests" / "python" / "python_reference"
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [str(exe), str(scenario), str(num_envs), str(seed), str(steps)]
        cmd += ["--time"] if time else [os.path.join(tmp, "trace.bin")]
        if actions is not None:
            np.ascontiguousarray(actions, dtype=np.float32).tofile(os.path.join(tmp, "a.bin"))
            cmd += ["--actions", os.path.join(tmp, "a.bin")]
        if policy is not None:
            cmd += ["--policy", str(policy)]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        if time:
            return float(out.split()[1])
        return Trace(os.path.join(tmp, "trace.bin"), steps)
