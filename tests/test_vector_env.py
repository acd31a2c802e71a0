"""The vector env (env/vector.py) against N single envs: lane i seeded with seed + i is
`gymnasium.make(id)` seeded with seed + i, bit for bit, across next-step autoresets; its
masks, its options and resets, and the errors it raises."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from hypothesis import given, settings
from hypothesis import strategies as st

import windscout
from windscout.env.vector import WIND_DRAWS, SurveyVectorEnv
from windscout.errors import ConfigError, InvalidActionError, WindscoutError
from windscout.world.dynamics import NAMES

IDS = ["windscout/Survey-v0"] + [f"windscout/{n}-v0" for n in windscout.preset_names()]
# planar-5x5 with goals relocated every 2 episodes, a step limit and a small battery: every
# way an episode ends, and the layout changing under the lanes.
RELOCATING = {"goals.layout": "random", "goals.cells": None, "goals.count": 3,
              "goals.relocate_every": 2,
              "goals.on_cell_centres": False, "goals.radius_m": [0.3, 0.8]}
SHORT = {"world.max_steps": 6, "battery.capacity": 60.0}


def _pair(env_id: str, n: int, overrides: dict | None = None):
    kwargs = {} if overrides is None else {"overrides": overrides}
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    ref = SyncVectorEnv([lambda: gym.make(env_id, **kwargs) for _ in range(n)])
    return vec, ref


def _same(got, want, where) -> None:
    """The vector env's (obs, reward, terminated, truncated, infos) are the reference's."""
    for k, name in enumerate(("obs", "reward", "terminated", "truncated")):
        assert np.array_equal(got[k], want[k]), (where, name, got[k], want[k])
        if isinstance(want[k], np.ndarray):
            assert got[k].dtype == want[k].dtype, (where, name)
    infos, ref = got[4], want[4]
    names = {k for k in ref if not k.startswith("_")}
    assert set(infos) == names - {"termination"} | {"termination_code"}, where
    assert infos["termination_code"].dtype == np.int8
    for key in names:
        if key == "termination":
            mine = np.array([NAMES[c] if c else None for c in infos["termination_code"]],
                            dtype=object)
        else:
            mine = infos[key]
        for i in np.flatnonzero(ref["_" + key]):  # the lanes the reference reported
            want_i = list(ref[key][i]) if key in ("position_m", "wind") else ref[key][i]
            assert np.array_equal(np.asarray(mine[i]), np.asarray(want_i)), (
                where, key, i, mine[i], ref[key][i])
        if key != "termination" and key in _DTYPES:
            assert mine.dtype == _DTYPES[key], (where, key)


_DTYPES = {"action_mask": np.int8, "battery": np.float64, "energy": np.float64,
           "new_detections": np.int64, "detected": np.int64, "goals": np.int64,
           "position_m": np.float64, "wind": np.float64, "wind_level": np.float64,
           "recharged": np.bool_, "flight_time_s": np.float64, "layout": np.int64}


def _actions(rng, infos, stay, cells, inside=0.85):
    """Random valid actions; most of them keep the drone on the grid (longer episodes)."""
    mask = infos["action_mask"].astype(bool)
    keep = mask & stay[cells]
    use = np.where((rng.random(len(mask)) < inside)[:, None] & keep.any(1)[:, None], keep, mask)
    return np.argmax(use * (1.0 + rng.random(use.shape)), axis=1)


def _run(env_id, n, steps, seed, overrides=None, inside=0.85):
    vec, ref = _pair(env_id, n, overrides)
    got, want = vec.reset(seed=seed), ref.reset(seed=seed)
    _same((got[0], 0, 0, 0, got[1]), (want[0], 0, 0, 0, want[1]), "reset")
    stay = vec.unwrapped.model.grid.next_cell >= 0
    rng = np.random.default_rng(seed)
    infos = got[1]
    ends = set()
    for t in range(steps):
        cells = vec.unwrapped._cell
        a = _actions(rng, infos, stay, cells, inside)
        got, want = vec.step(a), ref.step(a)
        _same(got, want, t)
        infos = got[4]
        ends.update(NAMES[c] for c in infos["termination_code"] if c)
    return vec, ref, ends


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_gives_the_vector_env_for_every_id(env_id):
    vec = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec.unwrapped, SurveyVectorEnv)
    assert gym.spec(env_id).vector_entry_point == "windscout.env.vector:SurveyVectorEnv"
    assert vec.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    single = gym.make(env_id)
    assert vec.single_observation_space == single.observation_space
    assert vec.single_action_space == single.action_space
    obs, infos = vec.reset(seed=0)
    assert obs.shape == (3, 5) and obs in vec.observation_space
    assert infos["action_mask"].shape == (3, single.action_space.n)
    assert infos["action_mask"].dtype == np.int8
    obs, reward, terminated, truncated, infos = vec.step(infos["action_mask"].argmax(1))
    assert obs in vec.observation_space and reward.shape == (3,)
    assert terminated.dtype == truncated.dtype == np.bool_
    vec.close()


@pytest.mark.parametrize("scenario,overrides", [
    ("planar-5x5", None), ("sparse-charging", None), ("altitude-3d", None),
    ("altitude-3d", {"wind.kind": "shear"}), ("planar-5x5", RELOCATING), ("planar-5x5", SHORT)])
def test_lane_i_is_the_single_env_seeded_seed_plus_i(scenario, overrides):
    vec, _, ends = _run(f"windscout/{scenario}-v0", 6, 160, seed=11, overrides=overrides)
    assert vec.unwrapped._episode.min() >= 3  # autoresets happened in every lane
    if overrides is SHORT:
        assert {"truncated", "battery_empty", "left_domain"} <= ends
    if overrides is RELOCATING:
        assert vec.unwrapped._layout.min() >= 1  # the lanes moved on to later layouts


def test_exploration_630_lanes_match_single_envs():
    _run("windscout/exploration-630-v0", 3, 40, seed=5)


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 5), inside=st.floats(0.0, 1.0))
def test_bit_identity_for_any_seed_batch_and_policy(seed, n, inside):
    _run("windscout/planar-5x5-v0", n, 30, seed=seed, overrides=SHORT, inside=inside)


def test_wind_draws_continue_past_a_block():
    # More resets than one block of draws: the lane's stream goes on as the single env's.
    vec, ref = _pair("windscout/planar-5x5-v0", 2)
    vec.reset(seed=3)
    ref.reset(seed=3)
    for _ in range(WIND_DRAWS + 5):
        got = vec.reset(options={"reset_mask": np.array([True, False])})
        want = ref.reset(options={"reset_mask": np.array([True, False])})
        _same((got[0], 0, 0, 0, got[1]), (want[0], 0, 0, 0, want[1]), "reset")
    assert vec.unwrapped._episode.tolist() == [WIND_DRAWS + 5, 0]


def test_reset_options_seed_lists_and_partial_resets_match_single_envs():
    vec, ref = _pair("windscout/planar-5x5-v0", 4, RELOCATING)
    rng = np.random.default_rng(0)
    for options, seed in [(None, [1, 2, 3, 4]), ({"wind": 0.5}, [5, None, 7, None]), (None, 9),
                          ({"layout": 7}, None), ({"wind": -1.0, "layout": 2}, None),
                          ({"reset_mask": np.array([False, True, True, False])}, None),
                          ({"reset_mask": np.array([True, False, False, False]),
                            "wind": 1.0}, [5, 6, 7, 8])]:
        got = vec.reset(seed=seed, options=None if options is None else dict(options))
        want = ref.reset(seed=seed, options=None if options is None else dict(options))
        _same((got[0], 0, 0, 0, got[1]), (want[0], 0, 0, 0, want[1]), options)
        for t in range(12):
            a = np.argmax(vec.unwrapped.action_masks() * (1 + rng.random((4, 8))), axis=1)
            _same(vec.step(a), ref.step(a), (options, t))


def test_action_masks_are_the_info_masks_and_pruning_shows():
    vec = gym.make_vec("windscout/planar-5x5-v0", num_envs=2)  # the default mode
    assert isinstance(vec.unwrapped, SurveyVectorEnv)
    _, infos = vec.reset(seed=0)
    assert np.array_equal(vec.unwrapped.action_masks(), infos["action_mask"].astype(bool))
    # north then south: back in the start cell, north is pruned there
    vec.step(np.array([2, 2]))
    _, _, _, _, infos = vec.step(np.array([6, 6]))
    assert infos["action_mask"][:, 2].tolist() == [0, 0]
    assert np.array_equal(vec.unwrapped.action_masks(), infos["action_mask"].astype(bool))


@pytest.mark.parametrize("n", [0, -1, 1.5, True, "2"])
def test_num_envs_must_be_a_positive_integer(n):
    with pytest.raises(WindscoutError, match="num_envs"):
        SurveyVectorEnv(num_envs=n)


def test_invalid_actions_raise_and_leave_the_batch_as_it_was():
    vec, ref = _pair("windscout/planar-5x5-v0", 3)
    with pytest.raises(WindscoutError, match="reset"):
        vec.step(np.zeros(3, np.int64))
    vec.reset(seed=2)
    ref.reset(seed=2)
    vec.step(np.array([2, 2, 2]))
    ref.step(np.array([2, 2, 2]))
    vec.step(np.array([6, 6, 6]))
    ref.step(np.array([6, 6, 6]))
    with pytest.raises(InvalidActionError, match=r"sub-env 1: action 2 \(N\) was already taken"):
        vec.step(np.array([0, 2, 0]))  # lane 1's north is pruned
    with pytest.raises(InvalidActionError, match="sub-env 2: action 8 is outside"):
        vec.step(np.array([0, 0, 8]))
    with pytest.raises(InvalidActionError, match="shape"):
        vec.step(np.array([0, 0]))
    with pytest.raises(TypeError, match="integer indices"):
        vec.step(np.array([0.0, 0.0, 0.0]))
    _same(vec.step(np.array([0, 0, 0])), ref.step(np.array([0, 0, 0])), "after errors")


def test_bad_reset_options_are_refused():
    vec = gym.make_vec("windscout/planar-5x5-v0", num_envs=2)
    with pytest.raises(WindscoutError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.array([True, False])})  # before a full reset
    vec.reset(seed=0)
    with pytest.raises(WindscoutError, match="allowed"):
        vec.reset(options={"gust": 1})
    with pytest.raises(WindscoutError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.array([False, False])})
    with pytest.raises(WindscoutError, match="layout"):
        vec.reset(options={"layout": -1})
    with pytest.raises(WindscoutError, match="seeds"):
        vec.reset(seed=[1, 2, 3])


def test_gusty_winds_are_refused_with_a_clear_error():
    with pytest.raises(ConfigError, match="steady winds only"):
        gym.make_vec("windscout/planar-5x5-v0", num_envs=2,
                     overrides={"wind.kind": "gusts"})


def test_a_layout_option_then_autoresets_on_a_layout_that_never_moves():
    # Random balls that never relocate: a reset to layout 2 by option, then autoresets go
    # back to layout 0, whose tables the vector env had dropped (it once kept flying layout
    # 2's detections while reporting layout 0).
    vec, ref = _pair("windscout/planar-5x5-v0", 2, {"goals.layout": "random",
                                                     "goals.cells": None, "goals.count": 3})
    got, want = vec.reset(seed=1, options={"layout": 2}), ref.reset(seed=1, options={"layout": 2})
    _same((got[0], 0, 0, 0, got[1]), (want[0], 0, 0, 0, want[1]), "reset")
    rng = np.random.default_rng(1)
    for t in range(60):
        a = np.argmax(vec.unwrapped.action_masks() * (1 + rng.random((2, 8))), axis=1)
        _same(vec.step(a), ref.step(a), t)
    assert vec.unwrapped._episode.min() >= 1 and set(vec.unwrapped._layout.tolist()) == {0}
