"""artpilot.Sim2dEnv: Gymnasium conformance, hand-worked kinematics and sensors, episode ends, errors,
rendering, and the same trajectory as the Rust env bit for bit."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from conftest import CRATES, bits
from gymnasium.utils.env_checker import check_env

import artpilot
from artpilot import ENV_ID, Sim2dEnv
from artpilot._native import sim2d_rollout
from artpilot._sim2d import sim2d_config

EMPTY = {"rects": []}  # no obstacles: only the four borders


def test_registered_and_makes_without_arguments():
    assert ENV_ID == "artpilot/Sim2d-v0" and ENV_ID in gym.registry
    env = gym.make(ENV_ID)
    assert env.observation_space == gym.spaces.Box(0.0, 1.0, (5,), np.float32)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    assert env.unwrapped.layout_name == "training"
    # configs/paper-2d.toml's training settings
    assert env.unwrapped.config == {
        "layout": "training",
        "max_steps": 1000,
        "speed": 3.0,
        "turn_deg": 6.0,
        "sensor_range": 60.0,
        "start_jitter": {"heading_deg": 0.0, "position_px": 0.0},
    }
    assert len(env.unwrapped.obstacles()) == 15


def test_check_env_passes():
    check_env(Sim2dEnv(), skip_render_check=True)
    # made through gymnasium.make (so it has a spec): check_env also tries the other render modes
    check_env(gym.make(ENV_ID, layout="generalization", index=3, jitter="evaluation", render_mode="rgb_array").unwrapped)
    check_env(gym.make(ENV_ID, jitter="evaluation").unwrapped)


def test_check_env_passes_with_pixels():
    env = gym.make(ENV_ID, pixels=True, render_mode="rgb_array").unwrapped
    check_env(env)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"sensors", "pixels"}
    assert obs["pixels"].shape == env.observation_space["pixels"].shape
    assert obs["pixels"].dtype == np.uint8


def test_start_readings_worked_by_hand():
    # Start pose (40, 580), heading 0: the front bumper is at (60, 580), 20 px above the bottom
    # border (y = 600). The +90 degree ray points straight down: 20 px, reading 20/60 = 1/3; the
    # +45 degree ray meets the border after 20 / sin 45 = 20 sqrt 2 px: sqrt(2)/3. On the empty
    # layout the other three rays see nothing within 60 px: 1.
    obs, info = Sim2dEnv(layout=EMPTY).reset(seed=0)
    assert obs.dtype == np.float32
    assert obs[:3].tolist() == [1.0, 1.0, 1.0]
    assert obs[4] == pytest.approx(1 / 3, abs=2e-7)
    assert obs[3] == pytest.approx(math.sqrt(2) / 3, abs=2e-7)
    assert info == {"collision": False, "pose": (40.0, 580.0, 0.0), "steps": 0}


@pytest.mark.parametrize("a", [-1.0, 0.0, 0.5, 1.0])
def test_one_step_kinematics(a):
    # theta <- theta + 6 deg * a, then the centre moves 3 px along theta (y down).
    env = Sim2dEnv(layout=EMPTY)
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(np.array([a], dtype=np.float32))
    theta = math.radians(6.0) * a
    x, y, th = info["pose"]
    assert th == pytest.approx(theta, abs=1e-15)
    assert x == pytest.approx(40 + 3 * math.cos(theta), abs=1e-12)
    assert y == pytest.approx(580 + 3 * math.sin(theta), abs=1e-12)
    assert (reward, terminated, truncated, info["collision"], info["steps"]) == (1.0, False, False, False, 1)


def test_straight_into_the_right_border_at_step_180():
    # Straight along +x: the front bumper is at x = 60 + 3k after k steps and touches the right
    # border (x = 600, touching counts) at k = 180. Reward 1 for each step before, 0 for the collision.
    env = gym.make(ENV_ID, layout=EMPTY)
    env.reset(seed=0)
    total = 0.0
    for k in range(1, 181):
        _, r, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        total += r
        if terminated:
            break
    assert k == 180 and terminated and not truncated
    assert info["collision"] and r == 0.0 and total == 179.0
    assert info["pose"] == (580.0, 580.0, 0.0)
    with pytest.raises(RuntimeError, match="call reset"):
        env.unwrapped.step(np.zeros(1, dtype=np.float32))


def test_truncated_at_max_steps():
    env = Sim2dEnv(layout=EMPTY, max_steps=50)
    env.reset(seed=0)
    for _ in range(50):
        _, r, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
    assert truncated and not terminated and not info["collision"] and r == 1.0 and info["steps"] == 50


def test_action_forms_clipping_and_errors():
    env = Sim2dEnv(layout=EMPTY)
    ref = Sim2dEnv(layout=EMPTY)
    env.reset(seed=0)
    ref.reset(seed=0)
    _, _, _, _, info = env.step(np.array([3.0], dtype=np.float32))  # clipped to 1
    _, _, _, _, want = ref.step(np.array([1.0], dtype=np.float32))
    assert info["action_clipped"] and not want["action_clipped"]
    assert info["pose"] == want["pose"]
    for a in (0.25, [0.25], np.array([0.25]), np.float32(0.25), np.array([[0.25]], dtype=np.float32)):
        _, _, _, _, i1 = env.step(a)
        _, _, _, _, i2 = ref.step(np.array([0.25], dtype=np.float32))
        assert i1["pose"] == i2["pose"]
    with pytest.raises(ValueError, match=r"action\[0\] is NaN"):
        env.step(np.array([np.nan], dtype=np.float32))
    with pytest.raises(ValueError, match="action has 2 components, expected 1"):
        env.step(np.zeros(2, dtype=np.float32))
    with pytest.raises(ValueError, match="action has 2 components, expected 1"):
        env.step(np.zeros(4, dtype=np.float64)[::3])  # a strided view
    with pytest.raises(TypeError, match="action must be"):
        env.step("left")
    with pytest.raises(RuntimeError, match="call reset"):
        Sim2dEnv().step(np.zeros(1, dtype=np.float32))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"layout": "generalization"}, "is a family of 10 layouts"),
        ({"layout": "generalization", "index": 11}, r"numbered 1..=10"),
        ({"layout": "training", "index": 1}, "is a single layout"),
        ({"layout": "nowhere"}, "unknown layout"),
        ({"layout": {"rects": [{"x": 580, "y": 10, "w": 30, "h": 30}]}}, "not wholly inside the field"),
        ({"layout": {"rect": []}}, "invalid Sim2d configuration"),
        ({"jitter": "wild"}, "jitter must be one of"),
        ({"jitter": {"heading_deg": 200.0}}, r"start_jitter.heading_deg = 200 is outside the allowed range \[0, 180\]"),
        ({"jitter": {"heading": 1.0}}, "unknown keys"),
        ({"speed": 0.0}, r"speed = 0 is outside the allowed range \(0, 100\]"),
        ({"max_steps": 0}, r"max_steps must be an integer in 1..=1000000"),
        ({"render_mode": "human"}, "render_mode must be None or 'rgb_array'"),
    ],
)
def test_bad_configuration_is_a_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Sim2dEnv(**kwargs)


def test_family_member_and_inline_layouts():
    assert Sim2dEnv(layout="generalization", index=3).layout_name == "generalization:3"
    assert Sim2dEnv(layout="generalization-dense:10").layout_name == "generalization-dense:10"
    assert len(Sim2dEnv(layout="generalization-dense", index=1).obstacles()) == 30
    rects = [{"x": 300, "y": 300, "w": 40, "h": 20}]
    env = Sim2dEnv(layout={"rects": rects})
    assert env.layout_name == "custom" and env.obstacles() == [(300.0, 300.0, 40.0, 20.0)]
    assert len(Sim2dEnv(layout={"generator": {"seed": 7, "count": 4}}).obstacles()) == 4


def test_evaluation_jitter_is_seeded_and_bounded():
    env = Sim2dEnv(jitter="evaluation")
    poses = []
    for seed in range(20):
        _, a = env.reset(seed=1_000_000 + seed)
        _, b = env.reset(seed=1_000_000 + seed)
        assert a["pose"] == b["pose"]
        x, y, th = a["pose"]
        assert abs(x - 40) <= 10 and abs(y - 580) <= 10 and abs(th) <= math.radians(30)
        poses.append(a["pose"])
    assert len(set(poses)) == 20
    # reset() continues the env's own stream: deterministic from construction
    first = [Sim2dEnv(jitter="evaluation").reset()[1]["pose"] for _ in range(2)]
    assert first[0] == first[1]
    # no jitter: the paper's exact pose whatever the seed
    assert Sim2dEnv().reset(seed=5)[1]["pose"] == (40.0, 580.0, 0.0)


def python_loop(env, seed, actions):
    """The wrapper's step loop with sim2d_rollout's protocol: reset(seed), reset() after each end."""
    resets = [env.reset(seed=seed)[0]]
    obs, rew, term, trunc, coll, pose = [], [], [], [], [], []
    done = False
    for a in actions:
        if done:
            resets.append(env.reset()[0])
        o, r, te, tr, info = env.step(np.array([a], dtype=np.float32))
        obs.append(o)
        rew.append(r)
        term.append(te)
        trunc.append(tr)
        coll.append(info["collision"])
        pose.append(info["pose"])
        done = te or tr
    return {
        "reset_obs": np.array(resets, dtype=np.float32),
        "obs": np.array(obs, dtype=np.float32),
        "reward": np.array(rew, dtype=np.float64),
        "terminated": np.array(term),
        "truncated": np.array(trunc),
        "collision": np.array(coll),
        "pose": np.array(pose, dtype=np.float64),
    }


@pytest.mark.parametrize(
    "kwargs, seed",
    [
        ({}, 0),
        ({"layout": "generalization", "index": 3, "jitter": "evaluation"}, 1_000_003),
        ({"layout": "generalization-dense", "index": 7, "jitter": "evaluation", "max_steps": 120}, 42),
    ],
)
def test_same_trajectory_as_the_rust_env_bit_for_bit(kwargs, seed):
    # 1,000 steps of seeded actions in [-1.2, 1.2] (some clipped), several episodes: the Python
    # wrapper (gym.make, numpy in and out) against sim2d's Env driven by a plain Rust loop.
    actions = np.random.default_rng(seed).uniform(-1.2, 1.2, 1000).astype(np.float32)
    actions[::97] = 0.0
    env = gym.make(ENV_ID, **kwargs)
    got = python_loop(env, seed, actions)
    want = sim2d_rollout(json.dumps(sim2d_config(**kwargs)), seed, actions)
    assert set(got) == set(want)
    assert want["obs"].shape == (1000, 5) and len(want["reset_obs"]) >= 2
    for key in ("reset_obs", "obs", "reward", "pose"):
        assert np.array_equal(bits(got[key]), bits(want[key])), key
    for key in ("terminated", "truncated", "collision"):
        assert np.array_equal(got[key], want[key]), key
    assert want["terminated"].sum() + want["truncated"].sum() >= len(want["reset_obs"]) - 1


def test_same_seed_same_trajectory():
    actions = np.random.default_rng(1).uniform(-1, 1, 300).astype(np.float32)
    a = python_loop(Sim2dEnv(jitter="evaluation"), 9, actions)
    b = python_loop(Sim2dEnv(jitter="evaluation"), 9, actions)
    for key in a:
        assert np.array_equal(a[key], b[key])


def test_render_rgb_array_draws_the_car():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    # sim2d's renderer: 8 px padding and a 36 px caption above the 600 px field, 1 px per px,
    # so the car's centre (40, 580) is pixel (row 44 + 580, column 8 + 40), filled red.
    r, g, b = (int(v) for v in frame[44 + 580, 8 + 40])
    assert r > 180 and g < 80 and b < 80
    # an empty field cell far from everything is the background, not red
    r, g, b = (int(v) for v in frame[44 + 300, 8 + 300])
    assert g > 200
    assert Sim2dEnv().render() is None  # no render mode: nothing


def test_module_surface():
    assert artpilot.__version__
    assert "FuzzyART" in dir(artpilot)
    with pytest.raises(AttributeError):
        artpilot.Nope  # noqa: B018


# The runner's generalization protocol (crates/runner/README.md): every member of the family,
# 5 episodes with the evaluation jitter, episode k reset with seed eval.seed + k = 1000000 + k.
EVAL_SEED, EPISODES = 1_000_000, 5
RESULTS = CRATES.parent / "docs" / "results" / "paper-2d"


def generalization_episodes(policy):
    """(layout, episode, reward, steps, collided) of `policy(obs) -> a` under the runner's protocol."""
    out = []
    for i in range(1, 11):
        env = gym.make(ENV_ID, layout="generalization", index=i, jitter="evaluation")
        for k in range(EPISODES):
            obs, _ = env.reset(seed=EVAL_SEED + k)
            total, steps = 0.0, 0
            while True:
                obs, r, terminated, truncated, info = env.step(np.array([policy(obs)], dtype=np.float32))
                total += r
                steps += 1
                if terminated or truncated:
                    break
            out.append((f"generalization:{i}", k, total, steps, info["collision"]))
    return out


def reactive(obs):
    # sim2d's `reactive` baseline, in float32 as the crate computes it (crates/sim2d/src/baseline.rs).
    f = np.float32
    left, right = f(obs[0]) + f(obs[1]), f(obs[3]) + f(obs[4])
    a = float(np.clip(f(2.0) * (right - left), -1.0, 1.0))
    if obs[2] < 1.0 and abs(a) < 0.5:
        a = 1.0 if right >= left else -1.0
    return a


def test_reactive_baseline_reproduces_the_runners_reference_row():
    # The "reactive (baseline)" column of docs/results/paper-2d/report.md, computed in Rust by
    # sim2d::evaluate_baseline for the runner's report: the Python env, a Python copy of the policy
    # and a Python episode loop give the same per-layout means.
    want = [651.80, 680.80, 209.20, 259.00, 420.80, 603.80, 918.00, 191.60, 391.60, 1000.00]
    episodes = generalization_episodes(reactive)
    got = [np.mean([e[2] for e in episodes if e[0] == f"generalization:{i}"]) for i in range(1, 11)]
    assert [round(g, 2) for g in got] == want


def test_saturated_policy_reproduces_a_committed_runner_run():
    # The runner's DDPG seed 0 of the committed paper-2d results ended saturated at a = -1 (its
    # training-layout reward is 14.7 at every late record): its generalization.csv rows for the
    # final model are the episodes of the constant policy a = -1, episode by episode.
    path = RESULTS / "DDPG" / "seed-0" / "generalization.csv"
    if not path.is_file():
        pytest.skip(f"{path} is not there")
    import csv

    rows = [r for r in csv.DictReader(path.open()) if r["model"] == "final"]
    want = [(r["layout"], int(r["episode"]), float(r["reward"]), int(r["steps"]), r["collided"] == "true") for r in rows]
    assert generalization_episodes(lambda obs: -1.0) == want
