"""The SB3 adapter (env/sb3.py): SB3's VecEnv conventions over the vector env, and a short
MaskablePPO run. Needs the deep extra (sb3-contrib, torch): `make test-deep`."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytestmark = pytest.mark.deep
pytest.importorskip("sb3_contrib")

from sb3_contrib import MaskablePPO  # noqa: E402
from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import windscout  # noqa: E402, F401
from windscout.env.sb3 import SB3VecEnv  # noqa: E402


def test_adapter_matches_sb3s_dummy_vec_env_over_single_envs():
    n = 4
    ours = SB3VecEnv.make("planar-5x5", num_envs=n, seed=3)
    ref = DummyVecEnv([lambda: gym.make("windscout/planar-5x5-v0") for _ in range(n)])
    ref.seed(3)
    assert np.array_equal(ours.reset(), ref.reset())
    assert is_masking_supported(ours)
    rng = np.random.default_rng(0)
    ended = 0
    for t in range(200):
        masks = get_action_masks(ours)
        assert masks.shape == (n, 8) and masks.dtype == bool
        assert np.array_equal(masks, np.stack(ref.env_method("action_masks")))
        actions = np.argmax(masks * (1 + rng.random(masks.shape)), axis=1)
        ours.step_async(actions)
        ref.step_async(actions)
        (obs, rew, done, infos), (obs2, rew2, done2, infos2) = ours.step_wait(), ref.step_wait()
        assert np.array_equal(obs, obs2), t
        assert np.array_equal(rew, rew2) and rew.dtype == rew2.dtype == np.float32, t
        assert np.array_equal(done, done2), t
        for i in np.flatnonzero(done):
            assert np.array_equal(infos[i]["terminal_observation"],
                                  infos2[i]["terminal_observation"])
            assert infos[i]["TimeLimit.truncated"] == infos2[i]["TimeLimit.truncated"]
        ended += int(done.sum())
    assert ended > 20


def test_maskable_ppo_learns_a_few_steps():
    env = SB3VecEnv.make("planar-5x5", num_envs=4, seed=0)
    model = MaskablePPO("MlpPolicy", env, n_steps=32, batch_size=64, seed=0, device="cpu")
    model.learn(total_timesteps=256)
    obs = env.reset()
    actions, _ = model.predict(obs, action_masks=env.action_masks(), deterministic=True)
    assert env.action_masks()[np.arange(4), actions].all()
