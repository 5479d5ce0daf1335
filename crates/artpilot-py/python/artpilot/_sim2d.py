"""``artpilot.Sim2dEnv``: the ``sim2d`` crate's 2D obstacle world as a ``gymnasium.Env``."""

import json
from numbers import Integral, Real

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._native import Sim2dCore

#: The id ``import artpilot`` registers: ``gymnasium.make("artpilot/Sim2d-v0")``.
ENV_ID = "artpilot/Sim2d-v0"

#: Start jitters by name: configs/paper-2d.toml's ``start_jitter`` (training: the paper's exact
#: pose) and ``eval_jitter`` (evaluation and generalization: +-30 deg, +-10 px).
JITTERS = {
    "training": {"heading_deg": 0.0, "position_px": 0.0},
    "none": {"heading_deg": 0.0, "position_px": 0.0},
    "evaluation": {"heading_deg": 30.0, "position_px": 10.0},
}


def _jitter(jitter):
    if isinstance(jitter, str):
        if jitter not in JITTERS:
            raise ValueError(f"jitter must be one of {sorted(JITTERS)} or a dict, got {jitter!r}")
        return dict(JITTERS[jitter])
    if isinstance(jitter, dict):
        unknown = set(jitter) - {"heading_deg", "position_px"}
        if unknown:
            raise ValueError(f"jitter: unknown keys {sorted(unknown)}; expected heading_deg, position_px")
        return {k: float(jitter.get(k, 0.0)) for k in ("heading_deg", "position_px")}
    raise ValueError(f"jitter must be a name ({sorted(JITTERS)}) or a dict, got {jitter!r}")


def _layout(layout, index):
    if isinstance(layout, dict):
        if index is not None:
            raise ValueError("index applies to a family name such as 'generalization', not an inline layout")
        return layout
    if not isinstance(layout, str):
        raise ValueError(f"layout must be a name or an inline dict ({{'rects': ...}} or {{'generator': ...}}), got {layout!r}")
    if index is None:
        return layout
    if isinstance(index, bool) or not isinstance(index, Integral):
        raise ValueError(f"index must be an integer (1-based member of the family), got {index!r}")
    return f"{layout}:{int(index)}"


def sim2d_config(layout="training", index=None, jitter="training", max_steps=1000, speed=3.0, turn_deg=6.0,
                 sensor_range=60.0):
    """The ``[env.sim2d]`` section (as a dict) that :class:`Sim2dEnv` builds its world from."""
    for name, value in (("speed", speed), ("turn_deg", turn_deg), ("sensor_range", sensor_range)):
        if isinstance(value, bool) or not isinstance(value, Real):
            raise ValueError(f"{name} must be a number, got {value!r}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, Integral) or not 1 <= max_steps <= 1_000_000:
        raise ValueError(f"max_steps must be an integer in 1..=1000000, got {max_steps!r}")
    return {
        "layout": _layout(layout, index),
        "max_steps": int(max_steps),
        "speed": float(speed),
        "turn_deg": float(turn_deg),
        "sensor_range": float(sensor_range),
        "start_jitter": _jitter(jitter),
    }


class Sim2dEnv(gym.Env):
    """The paper's 2D obstacle world (Ye & Zhou, section IV-A, Table 1, eq. 13), compiled.

    A 40 x 20 px car drives at 3 px per step through a 600 x 600 px field of rectangular obstacles;
    the action turns it by 6 degrees times a, a in [-1, 1] (a > 0 turns right on screen); five
    60 px range sensors (at -90, -45, 0, 45, 90 degrees, -90 = the car's left) give the
    observation, distance / 60 in [0, 1]. Reward 1 per step without collision, 0 for the
    colliding step, which terminates; ``max_steps`` steps truncate.

    Parameters
    ----------
    layout : str or dict, default="training"
        A built-in layout (``"training"``, ``"generalization:3"``), a family with ``index``
        (``"generalization"``, ``"generalization-dense"``), or an inline layout
        (``{"rects": [{"x": ..., "y": ..., "w": ..., "h": ...}]}`` or ``{"generator": {"seed": 7}}``).
    index : int or None, default=None
        Member of the family ``layout`` (1-based, as the paper's Index).
    jitter : str or dict, default="training"
        Start jitter at every reset: ``"training"`` (none: the paper's pose), ``"evaluation"``
        (+-30 degrees, +-10 px) or ``{"heading_deg": h, "position_px": p}``.
    max_steps, speed, turn_deg, sensor_range :
        Physics (defaults: configs/paper-2d.toml).
    pixels : bool, default=False
        Observation ``{"sensors": Box(0, 1, (5,)), "pixels": Box(0, 255, (H, W, 3), uint8)}``, the
        frame drawn by sim2d's renderer at every step (slow: ~18 ms per step).
    render_mode : {"rgb_array", None}
        ``render()`` returns the frame (layout, car, rays, this episode's trajectory).

    ``reset(seed=s)`` re-seeds the start jitter from s (as the runner's evaluation episodes
    ``eval.seed + k``); ``reset()`` continues the env's own stream. ``info`` carries
    ``collision``, ``pose`` = (x, y, theta) (px, y down; radians), ``steps`` and (after a step)
    ``action_clipped``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, layout="training", index=None, jitter="training", max_steps=1000, speed=3.0,
                 turn_deg=6.0, sensor_range=60.0, pixels=False, render_mode=None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.config = sim2d_config(layout, index, jitter, max_steps, speed, turn_deg, sensor_range)
        self._core = Sim2dCore(json.dumps(self.config))
        self.render_mode = render_mode
        self.pixels = bool(pixels)
        sensors = spaces.Box(0.0, 1.0, shape=(5,), dtype=np.float32)
        if self.pixels:
            h, w, _ = self._core.render_rgb().shape
            frame = spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8)
            self.observation_space = spaces.Dict({"sensors": sensors, "pixels": frame})
        else:
            self.observation_space = sensors
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

    @property
    def layout_name(self):
        """The layout's name (``training``, ``generalization:3``, ``custom``)."""
        return self._core.layout_name

    @property
    def pose(self):
        """The car's pose (x, y, theta): centre in px (y down), heading in radians."""
        return self._core.pose()

    def obstacles(self):
        """The obstacles as (x, y, w, h) rectangles, px (borders not included)."""
        return self._core.obstacles()

    def _obs(self, sensors):
        if self.pixels:
            return {"sensors": sensors, "pixels": self._core.render_rgb()}
        return sensors

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, Integral) or not 0 <= seed < 2**64):
            raise ValueError(f"seed must be None or an integer in [0, 2**64), got {seed!r}")
        obs = self._core.reset(None if seed is None else int(seed))
        return self._obs(obs), {"collision": False, "pose": self._core.pose(), "steps": 0}

    def step(self, action):
        obs, reward, terminated, truncated, info = self._core.step(action)
        return self._obs(obs), reward, terminated, truncated, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._core.render_rgb()
        return None


def register():
    """Registers :data:`ENV_ID` with gymnasium (once)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="artpilot._sim2d:Sim2dEnv")
