"""ImpedanceSwitch: the agent chooses the impedance of the impact envs' inner loop.

Paper 003's switching law (37) decides, every control period, between a small and a large
impedance mass from the sign of x'x''. This wrapper hands that decision (or the impedance itself)
to an agent: the inner impedance loop (7)-(8) of the analytic baselines still computes the
actuator command, so the agent learns the schedule, not the force control.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import contactgym

from .validation import decision_settings, hold, unit_box_action

_IMPACT_ENVS = ("ImpactEnv", "ArmImpactEnv")


class ImpedanceSwitch(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Impedance of the normal axis as the action, for ``Impact-v0`` and ``ArmImpact-v0``.

    Args:
        env: an impact env (wrapped or not).
        mode: ``"discrete"`` (default): ``Discrete(2)``, 0 -> M_min, 1 -> M_max, damping
            ``B_d``; ``"continuous"``: ``Box(-1, 1, (2,))`` mapped log-uniformly onto
            ``M_range`` x ``B_range`` (M_d, B_d).
        M_min, M_max, B_d: the discrete choices (paper defaults 1, 10, 1).
        M_range, B_range: (low, high) of the continuous mode (both > 0).
        decision_period: control periods each decision is held for (1 = decide every period,
            like (37)); an episode of N control steps is ceil(N / decision_period) decisions.
        observe_impedance: add the current (M_d, B_d) under the observation key "impedance".
        change_penalty: subtracted from the reward of a decision that switches the mass (M_d
            differs from the previous decision's; the episode starts at M_max), against
            chattering; 0 (default) leaves the env's reward as it is.

    A decision's reward is the sum of the env's rewards over its held control steps, minus the
    penalty. ``info`` is the last held step's (its ``episode_metrics`` where the episode ended
    there) with ``"reward_terms"`` replaced by the terms summed over the held steps plus
    ``"change_penalty"`` (the penalty, negated: the terms still sum to the reward), and adds
    ``"impedance"`` ({"M_d", "B_d"}) and ``"switches"`` (mass changes so far). Bad actions (not in
    the space, NaN) and bad settings raise ``ValueError``.
    """

    def __init__(
        self,
        env,
        mode: str = "discrete",
        M_min: float = 1.0,
        M_max: float = 10.0,
        B_d: float = 1.0,
        M_range=(0.01, 100.0),
        B_range=(0.1, 1e4),
        decision_period: int = 1,
        observe_impedance: bool = False,
        change_penalty: float = 0.0,
    ):
        if type(env.unwrapped).__name__ not in _IMPACT_ENVS:
            raise ValueError(
                f"ImpedanceSwitch applies to {_IMPACT_ENVS}, got {type(env.unwrapped).__name__}"
            )
        if mode not in ("discrete", "continuous"):
            raise ValueError(f"mode must be 'discrete' or 'continuous', got {mode!r}")
        for name, v in (("M_min", M_min), ("M_max", M_max)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if not (np.isfinite(B_d) and B_d >= 0):
            raise ValueError(f"B_d must be a finite number >= 0, got {B_d!r}")
        for name, rng in (("M_range", M_range), ("B_range", B_range)):
            lo, hi = (float(x) for x in rng)
            if not (0 < lo < hi and np.isfinite(hi)):
                raise ValueError(f"{name} must be (low, high) with 0 < low < high, got {rng!r}")
        decision_period, change_penalty = decision_settings(decision_period, change_penalty)
        gym.utils.RecordConstructorArgs.__init__(
            self,
            mode=mode,
            M_min=M_min,
            M_max=M_max,
            B_d=B_d,
            M_range=M_range,
            B_range=B_range,
            decision_period=decision_period,
            observe_impedance=observe_impedance,
            change_penalty=change_penalty,
        )
        gym.Wrapper.__init__(self, env)
        self.mode = mode
        self.choices = (float(M_min), float(M_max))
        self.B_d = float(B_d)
        self.log_low = np.log([M_range[0], B_range[0]])
        self.log_high = np.log([M_range[1], B_range[1]])
        self.decision_period = decision_period
        self.change_penalty = change_penalty
        self.observe_impedance = observe_impedance
        self.policy = contactgym.make_baseline(env, "fixed")
        if mode == "discrete":
            self.action_space = spaces.Discrete(2)
        else:
            self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        if observe_impedance:
            self.observation_space = spaces.Dict(
                {
                    **env.observation_space.spaces,
                    "impedance": spaces.Box(0.0, np.inf, shape=(2,), dtype=np.float64),
                }
            )
        self._impedance = (self.choices[1], self.B_d)
        self._switches = 0

    def impedance_for(self, action) -> tuple[float, float]:
        """(M_d, B_d) an action maps to."""
        if self.mode == "discrete":
            try:
                a = np.asarray(action).item()
            except (ValueError, TypeError):
                a = None
            if isinstance(a, bool) or a not in (0, 1):
                raise ValueError(f"action must be 0 (M_min) or 1 (M_max), got {action!r}")
            return self.choices[int(a)], self.B_d
        u = (unit_box_action(action, (2,)) + 1.0) / 2.0
        M, B = np.exp(self.log_low + u * (self.log_high - self.log_low))
        return float(M), float(B)

    def _obs(self, obs):
        if self.observe_impedance:
            obs = dict(obs)
            obs["impedance"] = np.array(self._impedance)
        return obs

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.policy.reset(seed=seed)
        self._obs_env = obs
        self._impedance = (self.choices[1], self.B_d)  # impact starts in the M_max phase
        self._switches = 0
        return self._obs(obs), info

    def step(self, action):
        M_d, B_d = self.impedance_for(action)
        switched = M_d != self._impedance[0]
        self._switches += int(switched)
        self._impedance = (M_d, B_d)
        obs, total, terms, terminated, truncated, info = hold(
            self.env,
            lambda o: self.policy.act_impedance(o, M_d, B_d),
            self._obs_env,
            self.decision_period,
        )
        self._obs_env = obs
        penalty = self.change_penalty if switched else 0.0
        terms["change_penalty"] = -penalty
        total -= penalty
        info = dict(info)
        info["reward_terms"] = terms
        info["impedance"] = {"M_d": M_d, "B_d": B_d}
        info["switches"] = self._switches
        return self._obs(obs), total, terminated, truncated, info
