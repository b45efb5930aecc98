"""GainSchedule: the action is a set of gains of an analytic baseline (variable-gain control).

Every control step the wrapped baseline computes the env's torque action from the observation,
with the gains the agent chose. This turns any (env, baseline) pair into a gain-scheduling task.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import contactgym

from .validation import decision_settings, hold, unit_box_action


class GainSchedule(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Action: ``Box(-1, 1, (k,))`` mapped onto k named gains of ``baseline``.

    Args:
        env: a contactgym env (wrapped or not).
        baseline: baseline name (see ``contactgym.list_baselines``).
        gains: names of the gains the agent sets (default: every gain with a finite range).
        ranges: ``{name: (low, high)}`` overriding the baseline's documented ``gain_ranges``.
        log_scale: ``"auto"`` (default): log-uniform where low > 0 and high/low >= 10, linear
            otherwise; ``True``: log-uniform for every gain (needs low > 0); ``False``: linear.
        observe_gains: add the current gains (normalised action values) under the observation
            key ``"gains"``.
        baseline_kwargs: fixed gain overrides passed to ``make_baseline``.
        decision_period: control steps each choice of gains is held for (1 = every step); an
            episode of N control steps is ceil(N / decision_period) decisions.
        relative: the action sets factors of the baseline's own gains instead of the gains:
            each chosen value multiplies the gain the baseline tuned for the episode (at reset,
            for the nominal conditions of its context: the hardware gains on a hardware
            profile), entry by entry for an array gain (per-axis gains keep their ratios).
            ``ranges`` are then factor ranges (default (0.25, 4) for every gain, always
            log-uniform, ``log_scale`` is not used),
            and the zero action is the tuned baseline exactly when the range is symmetric in
            log (low * high = 1): an agent starts from the analytic law and learns corrections.
        change_penalty: against chattering gains: subtracted from a decision's reward, times
            the L1 norm of the change of the normalised action from the previous decision's
            (sum of |a_i - a_i'| over the k gains, each in [-1, 1], so at most 2 k per
            decision; the first decision of an episode is free). 0 (default): no penalty.

    A gain whose baseline value is an array is set to the chosen scalar in every entry. The
    action must be finite and inside [-1, 1] (1e-6 tolerance), else ``ValueError``; bad settings
    raise ``ValueError`` too. A decision's reward is the sum of the env's rewards over its held
    steps minus the penalty. ``info`` is the last held step's (its ``episode_metrics`` where the
    episode ended there) with ``"reward_terms"`` replaced by the terms summed over the held steps
    plus ``"change_penalty"`` (the penalty, negated: the terms still sum to the reward), and adds
    ``"gains"`` (the values used).
    """

    def __init__(
        self,
        env,
        baseline: str,
        gains=None,
        ranges=None,
        log_scale="auto",
        observe_gains: bool = False,
        baseline_kwargs=None,
        decision_period: int = 1,
        change_penalty: float = 0.0,
        relative: bool = False,
    ):
        decision_period, change_penalty = decision_settings(decision_period, change_penalty)
        gym.utils.RecordConstructorArgs.__init__(
            self,
            baseline=baseline,
            gains=gains,
            ranges=ranges,
            log_scale=log_scale,
            observe_gains=observe_gains,
            baseline_kwargs=baseline_kwargs,
            decision_period=decision_period,
            change_penalty=change_penalty,
            relative=relative,
        )
        gym.Wrapper.__init__(self, env)
        self.decision_period = decision_period
        self.change_penalty = change_penalty
        if not isinstance(relative, bool):
            raise ValueError(f"relative must be True or False, got {relative!r}")
        self.relative = relative
        self.policy = contactgym.make_baseline(env, baseline, **(baseline_kwargs or {}))
        self._initial_gains = dict(self.policy.gains)  # restored at every reset
        self._tuned = None  # relative: the gains the baseline tuned at this episode's reset
        # relative: an untouched instance of the baseline, whose reset gives the tuned gains
        # (the driven one remembers the gains the agent set as explicit)
        self._reference = (
            contactgym.make_baseline(env, baseline, **(baseline_kwargs or {})) if relative else None
        )
        # the ranges the chosen values must stay in: factors (relative) or the gains' own
        available = (
            {g: (0.0, np.inf) for g in self.policy.default_gains}
            if relative
            else self.policy.gain_ranges
        )
        ranges = dict(ranges or {})
        unknown = set(ranges) - set(self.policy.default_gains)
        if unknown:
            raise ValueError(
                f"ranges given for unknown gains {sorted(unknown)}; "
                f"{baseline!r} has {sorted(self.policy.default_gains)}"
            )
        if gains is None:
            gains = [
                g
                for g in self.policy.default_gains
                if relative
                or np.all(np.isfinite(ranges.get(g, available.get(g, (-np.inf, np.inf)))))
            ]
        if relative:
            ranges = {g: ranges.get(g, (0.25, 4.0)) for g in gains}
        gains = list(gains)
        if not gains:
            raise ValueError(f"no gain to schedule for baseline {baseline!r}")
        self.gain_names = gains
        lows, highs = [], []
        for g in gains:
            if g not in self.policy.default_gains:
                raise ValueError(
                    f"baseline {baseline!r} has no gain {g!r}; gains: "
                    f"{sorted(self.policy.default_gains)}"
                )
            lo, hi = (float(v) for v in ranges.get(g, available.get(g, (-np.inf, np.inf))))
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(f"gain {g!r} needs a finite range low < high, got ({lo}, {hi})")
            base_lo, base_hi = available.get(g, (-np.inf, np.inf))
            if lo < base_lo or hi > base_hi:
                raise ValueError(
                    f"range ({lo}, {hi}) of gain {g!r} leaves its admissible range "
                    f"({base_lo}, {base_hi})"
                )
            if log_scale not in (True, False, "auto"):
                raise ValueError(f"log_scale must be True, False or 'auto', got {log_scale!r}")
            if log_scale is True and lo <= 0:
                raise ValueError(
                    f"log_scale needs a positive range for gain {g!r}, got "
                    f"({lo}, {hi}); pass log_scale=False or 'auto'"
                )
            lows.append(lo)
            highs.append(hi)
        self.low, self.high = np.array(lows), np.array(highs)
        if relative:  # factors: log-uniform, so 1/f and f are equally far from the zero action
            if np.any(self.low <= 0):
                raise ValueError(f"relative factor ranges must be > 0, got {ranges}")
            self.log = np.full(len(gains), True)
        elif log_scale == "auto":
            self.log = (self.low > 0) & (self.high >= 10 * self.low)
        else:
            self.log = np.full(len(gains), bool(log_scale))
        self.observe_gains = observe_gains
        self.action_space = spaces.Box(-1.0, 1.0, shape=(len(gains),), dtype=np.float32)
        if observe_gains:
            if not isinstance(env.observation_space, spaces.Dict):
                raise ValueError("observe_gains needs a Dict observation space")
            self.observation_space = spaces.Dict(
                {
                    **env.observation_space.spaces,
                    "gains": spaces.Box(-1.0, 1.0, shape=(len(gains),), dtype=np.float64),
                }
            )
        self._last_action = np.zeros(len(gains))
        self._decided = False  # a decision made in this episode (the first one is free)

    def gains_for(self, action) -> dict:
        """The gain values an action maps to."""
        a = (np.asarray(action, float) + 1.0) / 2.0
        linear = self.low + a * (self.high - self.low)
        with np.errstate(divide="ignore", invalid="ignore"):
            logs = np.exp(np.log(self.low) + a * (np.log(self.high) - np.log(self.low)))
        values = np.where(self.log, logs, linear)
        return dict(zip(self.gain_names, values.tolist(), strict=True))

    def _obs(self, obs):
        if self.observe_gains:
            obs = dict(obs)
            obs["gains"] = self._last_action.copy()
        return obs

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.policy.gains = dict(self._initial_gains)
        self.policy.reset(seed=seed)
        if self.relative:
            self._reference.reset(seed=seed)
            tuned = self._reference.gains
            self._tuned = {g: np.asarray(tuned[g], float) for g in self.gain_names}
            admissible = self.policy.gain_ranges
            for g, lo, hi in zip(self.gain_names, self.low, self.high, strict=True):
                a_lo, a_hi = admissible.get(g, (-np.inf, np.inf))
                values = np.concatenate(
                    [np.ravel(self._tuned[g] * lo), np.ravel(self._tuned[g] * hi)]
                )
                if np.any(values < a_lo) or np.any(values > a_hi):
                    raise ValueError(
                        f"factors ({lo}, {hi}) of gain {g!r} (tuned {self._tuned[g].tolist()}) "
                        f"leave its admissible range ({a_lo}, {a_hi})"
                    )
        self._obs_env = obs
        self._last_action = np.zeros(len(self.gain_names))
        self._decided = False
        return self._obs(obs), info

    def step(self, action):
        a = unit_box_action(action, self.action_space.shape)
        gains = self.gains_for(a)
        if self.relative:  # the tuned gains times the chosen factors (arrays entry by entry)
            gains = {k: (self._tuned[k] * v).tolist() for k, v in gains.items()}
        values = {}  # what the baseline takes: a scalar choice fills an array gain
        for k, v in gains.items():
            current = self.policy.gains[k]
            values[k] = np.full_like(np.asarray(current, float), v) if np.ndim(current) else v
        self.policy.set_gains(**values)
        obs, total, terms, terminated, truncated, info = hold(
            self.env, self.policy, self._obs_env, self.decision_period
        )
        self._obs_env = obs
        change = float(np.abs(a - self._last_action).sum()) if self._decided else 0.0
        penalty = self.change_penalty * change
        terms["change_penalty"] = -penalty
        self._last_action = a
        self._decided = True
        info = dict(info)
        info["reward_terms"] = terms
        info["gains"] = gains
        return self._obs(obs), total - penalty, terminated, truncated, info
