"""swarm.Controller and swarm.Policy against the tools: the scripted controller's episodes on
exp1a are swarm_eval's (every metric), and a checkpoint's policy flies a VectorEnv with the
C++ Controller's actions to the bit (feed-forward, recurrent and squashed SAC policies)."""

import json
import subprocess
import tempfile
import unittest

import numpy as np

import swarm
from reference import BINARY, EXP1A, SOURCE, run_reference, short_episodes


def fly_episode(env, controller):
    """Steps until world 0's episode ends; its EpisodeResult."""
    while True:
        _, _, _, truncated, info = env.step(controller.act())
        if truncated[0]:
            return info["episodes"][0]


def train_checkpoint(directory, config):
    """A checkpoint of a few updates of `config` on exp1a (swarm_learner, in-process actors)."""
    run = f"{directory}/{config}"
    subprocess.run([str(BINARY / "tools" / "swarm_learner"), "--config",
                    str(SOURCE / "configs" / f"{config}.pbtxt"), "--scenario", str(EXP1A),
                    "--run-dir", run, "--local-actors", "1", "--steps", "6000", "--quiet"],
                   check=True, capture_output=True)
    return sorted(__import__("pathlib").Path(run).glob("ckpt-*.pb"))[-1]


class ScriptedTest(unittest.TestCase):
    def test_scripted_episodes_are_swarm_evals(self):
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run([str(BINARY / "tools" / "swarm_eval"), "--scenarios", str(EXP1A),
                            "--seeds", "5", "--out", tmp, "--no-pictures", "--log-level",
                            "warn"], check=True)
            with open(f"{tmp}/eval.json") as f:
                report = json.load(f)
        episodes = report["scenarios"][0]["controllers"]["scripted"]["episodes"]
        surround = []
        for e in episodes:
            env = swarm.VectorEnv(str(EXP1A), 1, e["seed"])
            result = fly_episode(env, swarm.ScriptedController(env))
            self.assertEqual(json.loads(result.to_json()), e["result"], f"seed {e['seed']}")
            surround.append(result.surround_fraction)
        print(f"scripted on exp1a, seeds 1-5: surround {surround} (swarm_eval's)")
        self.assertEqual([e["seed"] for e in episodes], [1, 2, 3, 4, 5])


class PolicyTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.checkpoints = {c: train_checkpoint(cls.tmp.name, c) for c in ("ppo_fast", "cppo", "sac")}

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_policies_fly_as_the_tools_controller(self):
        # 200-step episodes: a recurrent policy's memory restarts at the reset after 200.
        scenario = short_episodes(self.tmp.name, 200)
        for name, checkpoint in self.checkpoints.items():
            with self.subTest(config=name):
                trace = run_reference(scenario, 2, 7, 300, policy=checkpoint)
                env = swarm.VectorEnv(str(scenario), 2, 7)
                policy = swarm.Policy(str(checkpoint))
                controller = swarm.Controller(env, policy)
                self.assertFalse(controller.scripted)
                resets = 0
                for t in range(300):
                    actions = controller.act()
                    ref = trace.steps[t]
                    self.assertTrue(np.array_equal(actions.ravel().view(np.uint32),
                                                   ref["actions"].view(np.uint32)),
                                    f"{name}: actions at step {t}")
                    obs, _, _, truncated, _ = env.step(actions)
                    self.assertTrue(np.array_equal(obs.ravel().view(np.uint32),
                                                   ref["obs"].view(np.uint32)))
                    resets += int(truncated.sum())
                self.assertEqual(resets, 2)

    def test_policy_acts_on_raw_observations(self):
        env = swarm.VectorEnv(str(EXP1A), 2, 3)
        policy = swarm.Policy(str(self.checkpoints["ppo_fast"]))
        self.assertEqual(policy.observation_size, env.observation_size)
        self.assertFalse(policy.recurrent)
        actions = policy.act(env.observations)
        self.assertEqual(actions.shape, (env.num_agents, 3))
        np.testing.assert_allclose(actions, swarm.Controller(env, policy).act(), atol=1e-6)

    def test_policy_refuses_a_world_it_cannot_observe(self):
        env = swarm.VectorEnv(str(SOURCE / "scenarios" / "exp1b_obstacles.pbtxt"), 1, 1)
        policy = swarm.Policy(str(self.checkpoints["ppo_fast"]))
        with self.assertRaisesRegex(ValueError, "tof block width"):
            swarm.Controller(env, policy)
        with self.assertRaisesRegex(ValueError, "observations must be"):
            policy.act(env.observations)


if __name__ == "__main__":
    unittest.main()
