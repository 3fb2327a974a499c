"""swarm.VectorEnv against the C++ WorldBatch (python_reference): the same observations,
rewards and dones to the bit over 900 steps that cross resets; observations as views of one
buffer; reset() as a new VectorEnv."""

import tempfile
import unittest

import numpy as np

import swarm
from reference import EXP1A, SCENARIOS, run_reference, short_episodes


def same_bits(a, b):
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(
        a.view(np.uint8), b.view(np.uint8))


class BitIdentityTest(unittest.TestCase):
    def compare(self, env, trace, steps, act):
        """Steps `env` with act(env, t) and checks each step against `trace`; returns the
        number of resets and the episode results seen."""
        self.assertTrue(same_bits(env.observations, trace.initial.reshape(env.observations.shape)))
        resets, results = 0, []
        for t in range(steps):
            actions = act(env, t)
            ref = trace.steps[t]
            self.assertTrue(same_bits(actions.ravel(), ref["actions"]), f"actions at step {t}")
            obs, rewards, terminated, truncated, info = env.step(actions)
            self.assertTrue(same_bits(obs.ravel(), ref["obs"]), f"observations at step {t}")
            self.assertTrue(same_bits(rewards, ref["rewards"]), f"rewards at step {t}")
            self.assertTrue(same_bits(truncated.view(np.uint8), ref["dones"]), f"dones at step {t}")
            self.assertFalse(terminated.any())
            if truncated.any():
                resets += int(truncated.sum())
                self.assertTrue(same_bits(env.final_observations.ravel(), ref["final_obs"]),
                                f"final observations at step {t}")
                self.assertEqual(sorted(info["episodes"]), list(np.flatnonzero(truncated)))
                results += list(info["episodes"].values())
            else:
                self.assertEqual(info["episodes"], {})
        return resets, results

    def test_scripted_run_is_the_cpp_batch_to_the_bit(self):
        # exp1a as it is (900-step episodes, 4 worlds as ppo_fast trains) and with 300-step
        # episodes, so that 900 steps end three episodes in each of 3 worlds.
        with tempfile.TemporaryDirectory() as tmp:
            for scenario, envs, episode_steps in ((EXP1A, 4, 900),
                                                  (short_episodes(tmp, 300), 3, 300)):
                trace = run_reference(scenario, envs, 11, 900)
                env = swarm.VectorEnv(str(scenario), envs, 11)
                controller = swarm.Controller(env)
                resets, results = self.compare(env, trace, 900, lambda e, t: controller.act())
                print(f"scripted, {scenario.name}, {envs} worlds: 900 steps, {resets} resets")
                episodes = 900 // episode_steps
                self.assertEqual(resets, envs * episodes)
                self.assertEqual([r.steps for r in results], [episode_steps] * resets)
                self.assertEqual([r.episode for r in results],
                                 [e for e in range(episodes) for _ in range(envs)])
                # The scripted swarm surrounds exp1a (docs/results.md: 1.00).
                self.assertGreaterEqual(min(r.surround_fraction for r in results), 0.8)

    def test_given_actions_are_the_cpp_batch_to_the_bit(self):
        # Obstacles, ToF rays and geodesic fields too; actions beyond [-1, 1] are clamped alike.
        with tempfile.TemporaryDirectory() as tmp:
            scenario = short_episodes(tmp, 400, SCENARIOS / "exp1b_obstacles.pbtxt")
            env = swarm.VectorEnv(str(scenario), 2, 5)
            actions = np.random.default_rng(3).uniform(-1.5, 1.5, (900, env.num_agents, 3))
            actions = actions.astype(np.float32)
            trace = run_reference(scenario, 2, 5, 900, actions=actions)
            resets, _ = self.compare(env, trace, 900, lambda e, t: actions[t])
        print(f"given actions, exp1b 400-step episodes, 2 worlds: 900 steps, {resets} resets")
        self.assertEqual(resets, 4)


class ZeroCopyTest(unittest.TestCase):
    def test_observations_and_rewards_are_views_of_one_buffer(self):
        env = swarm.VectorEnv(str(EXP1A), 2, 1)
        obs, _ = env.reset()
        address = obs.__array_interface__["data"][0]
        rewards_address = env.rewards.__array_interface__["data"][0]
        self.assertFalse(obs.flags.owndata)
        self.assertFalse(env.rewards.flags.owndata)
        controller = swarm.Controller(env)
        for _ in range(20):
            step_obs, rewards, _, truncated, _ = env.step(controller.act())
            self.assertEqual(step_obs.__array_interface__["data"][0], address)
            self.assertEqual(rewards.__array_interface__["data"][0], rewards_address)
            self.assertEqual(truncated.__array_interface__["data"][0],
                             env.dones.__array_interface__["data"][0])
        # The array reset() returned was overwritten in place: it is the buffer.
        self.assertTrue(same_bits(obs, step_obs))
        self.assertTrue(np.shares_memory(obs, env.observations))
        self.assertEqual(obs.shape, (env.num_agents, env.observation_size))
        self.assertEqual(obs.dtype, np.float32)
        self.assertEqual(truncated.dtype, np.bool_)
        # Read-only: what the controllers read is what the world wrote.
        for view in (obs, rewards, truncated, env.final_observations):
            self.assertFalse(view.flags.writeable)
            with self.assertRaises(ValueError):
                view[0] = 0


class ResetTest(unittest.TestCase):
    def test_reset_rebuilds_as_a_new_env(self):
        env = swarm.VectorEnv(str(EXP1A), 2, 4)
        first, _ = env.reset()
        self.assertIs(env.reset()[0], first)  # nothing stepped: nothing rebuilt
        kept = first.copy()
        actions = np.full((env.num_agents, 3), 0.5, np.float32)
        for _ in range(30):
            env.step(actions)
        old = env.observations
        obs, info = env.reset()
        self.assertTrue(same_bits(obs, kept))
        self.assertFalse(np.shares_memory(obs, old))
        before = old.copy()
        env.step(actions)
        self.assertTrue(same_bits(old, before))  # the old batch's view: kept, never written
        other = swarm.VectorEnv(str(EXP1A), 2, 9)
        obs, _ = env.reset(seed=9)
        self.assertEqual(env.seed, 9)
        self.assertTrue(same_bits(obs, other.observations))
        self.assertTrue(same_bits(env.step(actions)[0], other.step(actions)[0]))

    def test_reset_keeps_the_progress(self):
        # exp4's training mixture changes member at progress 0.667 (a stage of its own).
        hole = EXP1A.parent / "exp4_hole.pbtxt"
        fresh = swarm.VectorEnv(str(hole), 2, 3, training=True)
        fresh.set_progress(0.9)
        want, _ = fresh.reset()  # the progress changed since the build: rebuilt there
        early = swarm.VectorEnv(str(hole), 2, 3, training=True).reset()[0]
        self.assertFalse(same_bits(want, early))
        env = swarm.VectorEnv(str(hole), 2, 3, training=True)
        env.set_progress(0.9)
        for _ in range(10):
            env.step(np.zeros((env.num_agents, 3), np.float32))
        self.assertTrue(same_bits(env.reset()[0], want))

    def test_info_describes_each_world(self):
        env = swarm.VectorEnv(str(EXP1A), 3, 2)
        _, info = env.reset()
        for _ in range(5):
            _, _, _, _, info = env.step(np.zeros((env.num_agents, 3), np.float32))
        self.assertEqual(info["surround"].shape, (3,))
        self.assertTrue(((info["surround"] >= 0) & (info["surround"] <= 1)).all())
        self.assertEqual(info["components"].dtype, np.int32)
        self.assertTrue((info["components"] >= 1).all())
        self.assertEqual(env.agents_per_world, 23)
        self.assertEqual(env.action_size, 3)
        self.assertEqual(env.scenario_name, "exp1a_formation")


if __name__ == "__main__":
    unittest.main()
