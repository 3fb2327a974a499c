"""Bad input raises Python exceptions that name what is wrong, and never crashes: actions of
the wrong shape, dtype, layout or value, and scenario or checkpoint files that are missing
or wrong."""

import tempfile
import unittest

import numpy as np

import swarm
from reference import EXP1A


class ActionsTest(unittest.TestCase):
    def setUp(self):
        self.env = swarm.VectorEnv(str(EXP1A), 2, 1)
        self.n = self.env.num_agents

    def test_wrong_shape(self):
        for shape in [(self.n, 2), (self.n - 1, 3), (self.n * 3,), (2, 23, 3)]:
            with self.subTest(shape=shape):
                with self.assertRaisesRegex(ValueError, r"shape .* this env takes \(46, 3\)"):
                    self.env.step(np.zeros(shape, np.float32))

    def test_wrong_dtype(self):
        for dtype in [np.float64, np.int32, np.float16, np.dtype(">f4")]:
            with self.subTest(dtype=dtype):
                with self.assertRaisesRegex(ValueError, "float32"):
                    self.env.step(np.zeros((self.n, 3), dtype))

    def test_not_an_array(self):
        with self.assertRaisesRegex(TypeError, "numpy.ndarray"):
            self.env.step([[0.0, 0.0, 0.0]] * self.n)

    def test_not_contiguous(self):
        wide = np.zeros((self.n, 6), np.float32)
        with self.assertRaisesRegex(ValueError, "C-contiguous"):
            self.env.step(wide[:, ::2])
        with self.assertRaisesRegex(ValueError, "C-contiguous"):
            self.env.step(np.asfortranarray(np.zeros((self.n, 3), np.float32)))

    def test_not_finite(self):
        actions = np.zeros((self.n, 3), np.float32)
        actions[5, 1] = np.nan
        with self.assertRaisesRegex(ValueError, r"action \[5, 1\] is nan"):
            self.env.step(actions)
        actions[5, 1] = np.inf
        with self.assertRaisesRegex(ValueError, r"action \[5, 1\] is inf"):
            self.env.step(actions)

    def test_the_env_still_steps_after_refusing(self):
        with self.assertRaises(ValueError):
            self.env.step(np.zeros((1, 3), np.float32))
        obs, *_ = self.env.step(np.zeros((self.n, 3), np.float32))
        self.assertTrue(np.isfinite(obs).all())


class FilesTest(unittest.TestCase):
    def test_missing_scenario(self):
        with self.assertRaisesRegex(FileNotFoundError, "no_such.pbtxt:0: cannot open the file"):
            swarm.VectorEnv("no_such.pbtxt", 1, 1)

    def test_bad_scenario_names_file_line_and_field(self):
        with tempfile.NamedTemporaryFile("w", suffix=".pbtxt") as f:
            f.write('name: "bad"\narena_size: -5\n')
            f.flush()
            with self.assertRaisesRegex(swarm.ConfigError, r"\.pbtxt:2: arena_size"):
                swarm.VectorEnv(f.name, 1, 1)
            self.assertTrue(issubclass(swarm.ConfigError, ValueError))
        with tempfile.NamedTemporaryFile("w", suffix=".pbtxt") as f:
            f.write("no_such_field: 1\n")
            f.flush()
            with self.assertRaisesRegex(swarm.ConfigError, "no_such_field"):
                swarm.VectorEnv(f.name, 1, 1)

    def test_bad_num_envs(self):
        with self.assertRaisesRegex(ValueError, "num_envs is 0"):
            swarm.VectorEnv(str(EXP1A), 0, 1)

    def test_missing_or_bad_checkpoint(self):
        with self.assertRaises(FileNotFoundError):
            swarm.Policy("no_such_ckpt.pb")
        with tempfile.NamedTemporaryFile("wb", suffix=".pb") as f:
            f.write(b"not a checkpoint")
            f.flush()
            with self.assertRaisesRegex(swarm.CheckpointError, "not a swarm checkpoint"):
                swarm.Policy(f.name)

    def test_controller_takes_an_env_and_a_policy(self):
        with self.assertRaisesRegex(TypeError, "env must be a swarm.VectorEnv, not str"):
            swarm.Controller("env")
        env = swarm.VectorEnv(str(EXP1A), 1, 1)
        with self.assertRaisesRegex(TypeError, "policy must be a swarm.Policy or None, not str"):
            swarm.Controller(env, "ckpt.pb")

    def test_bad_progress(self):
        env = swarm.VectorEnv(str(EXP1A), 1, 1)
        with self.assertRaisesRegex(ValueError, "progress is 2"):
            env.set_progress(2.0)


if __name__ == "__main__":
    unittest.main()
