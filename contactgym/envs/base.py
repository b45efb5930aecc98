"""The lifecycle every contactgym env shares: seeding, physics, action checks, safety, rendering.

A task subclasses :class:`ContactEnv`, declares what it is and fills in the hooks:

- declarations (:mod:`contactgym.envs.schema`): ``params`` (constructor arguments),
  ``reset_options``, ``observation_fields``, ``log_columns``, ``physics``, ``baselines``;
- hooks: ``_setup`` (once, after the arguments are validated: models, action space),
  ``_build`` (each reset: the scene), ``_apply_action``, ``_observe`` (values by field key),
  ``_reward_terms`` (named terms; the reward is their sum), ``_after_step`` (log a row),
  ``_terminated``, ``_episode_metrics``, ``controller_context``.

The base class validates the arguments and reset options against the schema (one validator,
the same messages everywhere), builds the observation space from the fields and packs
``_observe``'s values by key, owns the :class:`~contactgym.sim.World`, the episode's duration and
its truncation, the :class:`~contactgym.envs.schema.EpisodeLog`, validates actions, detects
instability, and assembles the shared ``info`` keys and the end-of-episode
``info["episode_metrics"]``. ``examples/push_env.py`` is a complete env in about 100 lines.

Shared ``info`` keys: ``time`` (s), ``in_contact`` (bool), ``contact_force`` (N, normal force of
the main contact), ``is_success`` (bool), ``unstable`` (bool), ``reward_terms`` (dict of the
weighted terms whose sum is the reward; ``{"unstable": -100.0}`` at a blow-up); at the last
step, whether the env ended the episode or a ``TimeLimit`` of ``gymnasium.make`` cut it,
``episode_metrics`` (dict of floats/ints/bools, keys per env) and, for tasks with per-episode
environment parameters, ``episode_params``."""

from __future__ import annotations

import inspect
import math
import time as _time
import warnings
from importlib import import_module

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..sim import PhysicsSettings, World, display_problem, require_display
from .conditions import PROFILES, Range
from .schema import EpisodeLog, Param, Params, check_params

#: the conditions' generator is np.random.default_rng([seed, _CONDITIONS_STREAM])
_CONDITIONS_STREAM = 0x636F6E64


def _resolve(path: str):
    module, _, attr = path.partition(":")
    return getattr(import_module(module), attr)


class ContactEnv(gym.Env):
    """Base class of the contactgym envs (see the module docstring for the shared contract).

    Class attributes a task sets:
        physics: default :class:`PhysicsSettings` of the task.
        baselines: ``{name: "module:factory"}``; ``factory(env, **overrides) -> policy``.
        max_penetration: penetration (m) beyond which the physics counts as unstable.
        max_contact_force: the plausibility bound (N): a main-contact force above it is a
            numerical blow-up, not a result (no actuator of the task could produce it), and
            ends the episode as unstable, with ``episode_metrics["implausible_force"]``. An env
            sets it at reset from its actuator limits (None: no bound).
        max_abs_observation: any observation entry above this (or outside the finite bounds of
            its Box) also counts as a blow-up.
        params: the constructor arguments (:class:`~contactgym.envs.schema.Param`), validated
            and read as ``self.params.<name>``; the class signature lists them.
        reset_options: the reset options (Params; absent ones stay absent, unknown raise).
        condition_table: the sensing and environment conditions
            (:class:`~contactgym.envs.conditions.Condition`) with their ideal and hardware
            values; the base adds the ``conditions`` (profile), ``randomize`` and per-condition
            arguments and options, draws ``self.conditions`` at reset and keeps
            ``self.nominal_conditions`` (what a baseline may know); see
            :mod:`contactgym.envs.conditions`.
        default_conditions: the profile of the class ("ideal"; the ``*Hardware-v0`` ids pass
            ``conditions="hardware"``).
        observation_fields: the Dict observation (:class:`~contactgym.envs.schema.Field`).
        action_floats: whether ``_apply_action`` gets the checked action as a list of Python
            floats (for envs whose laws run on floats) instead of a float64 array (False).
        log_columns: the :class:`~contactgym.envs.schema.EpisodeLog` columns, one row per
            control step (``self.log``, cleared at reset).
        playback_speed: simulated seconds per second of video and of the GUI's wall clock (1 is
            real time; Impact-v0's 0.02 plays its 0.3 s in 15 s). See "Rendering" below.
        camera, render_size: the view and size (width, height) of the rgb_array frames; the GUI
            starts at the same view.

    Rendering: ``render_mode``
        - ``"rgb_array"``: ``render()`` returns the current frame (TinyRenderer, headless).
        - ``"rgb_array_list"``: the env captures a frame at every ``playback_speed /
          render_fps`` seconds of simulated time (after ``reset`` and the steps that reach a
          frame instant); ``render()`` returns the frames since the last call (often none).
          This is the mode for ``gymnasium.wrappers.RecordVideo``: the clip plays at
          ``render_fps`` with ``playback_speed`` simulated seconds per second, whatever the
          control rate (RecordVideo keeps the last frame of each call, so a control period
          longer than the frame spacing would drop frames; no env's default is). Under
          ``"rgb_array"`` RecordVideo records a frame per step. Creating an env in this mode
          silences RecordVideo's warning about an empty frame list.
        - ``"human"``: the PyBullet GUI, paced at ``playback_speed``;
          :class:`~contactgym.sim.DisplayError` where no display can be opened. On such a machine
          ``metadata["render_modes"]`` omits "human", so gymnasium's ``check_env`` checks the
          two rgb modes only.
        No rendering work enters ``step`` when ``render_mode`` is None.
    """

    metadata = {"render_modes": ["human", "rgb_array", "rgb_array_list"], "render_fps": 30}
    physics = PhysicsSettings()
    baselines: dict = {}
    max_penetration = 0.01
    max_contact_force: float | None = None
    #: the plausibility bound as a multiple of the largest tip force the actuators can hold at
    #: the start pose (:meth:`~contactgym.models.arms.ArmModel.max_tip_force`, every joint at
    #: its limit in the worst combination): a contact transient may pass the static force, not
    #: twice its largest value
    FORCE_BOUND_FACTOR = 2.0
    max_abs_observation = 1e6
    params: tuple = ()
    reset_options: tuple = ()
    condition_table: tuple = ()
    default_conditions = "ideal"
    observation_fields: tuple = ()
    action_floats = False
    log_columns: tuple = ()
    playback_speed = 1.0
    render_size = (320, 240)
    #: camera for rgb_array: eye, target and up vector in the world frame
    camera = {"eye": (1.2, -1.2, 1.0), "target": (0.3, 0.0, 0.3), "up": (0.0, 0.0, 1.0)}

    _param_schema: dict = {}
    _option_schema: dict = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        # the schemas by name, and a signature that lists the declared arguments (help(),
        # inspect.signature and IDEs show them as for a hand-written __init__)
        params, options = tuple(cls.params), tuple(cls.reset_options)
        cls._condition_specs = {c.name: c for c in cls.condition_table}
        if len(cls._condition_specs) != len(cls.condition_table):
            raise TypeError(f"{cls.__name__}'s condition_table names a condition twice")
        if cls.condition_table:
            randomize = Param(
                "randomize",
                False,
                kind="bool",
                doc="draw every condition with a randomize range per episode from it",
            )
            added = (
                Param(
                    "conditions",
                    cls.default_conditions,
                    kind="str",
                    choices=PROFILES,
                    doc="the profile of the sensing and environment conditions",
                ),
                randomize,
                *(c.argument() for c in cls.condition_table),
            )
            for name in {p.name for p in added} & {p.name for p in params + options}:
                raise TypeError(f"{cls.__name__} declares {name!r}, which its condition_table adds")
            params += added
            options += (randomize, *(c.argument() for c in cls.condition_table))
        cls._all_params = params
        cls._param_schema = {p.name: p for p in params}
        cls._option_schema = {p.name: p for p in options}
        if params and "__init__" not in cls.__dict__:
            P = inspect.Parameter
            sig = [
                P("render_mode", P.KEYWORD_ONLY, default=None),
                P("physics", P.KEYWORD_ONLY, default=None),
            ]
            sig += [P(p.name, P.KEYWORD_ONLY, default=p.default) for p in params]
            cls.__signature__ = inspect.Signature(sig)

    def __new__(cls, *args, **kwargs):
        obj = super().__new__(cls)
        obj._init_args = (args, kwargs)  # lets a pickled env be rebuilt with the same arguments
        return obj

    def __init__(self, render_mode: str | None = None, physics: dict | None = None, **kwargs):
        values = check_params(self._param_schema, kwargs, "argument", fill_defaults=True)
        self.params = Params(values)
        self.nominal_conditions = self.conditions = self._nominal_conditions()
        self._condition_rng = None  # the conditions' generator (seeded at reset)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or "
                f"None, got {render_mode!r}"
            )
        if render_mode == "human":
            require_display()  # a clear error now, not a dead process at the first reset
        if render_mode == "rgb_array_list":
            # RecordVideo warns whenever render() returns no frame, as if the caller had taken
            # it; between frame instants that is this mode's design, so that one message is
            # silenced (its text and the wrapper's module only)
            warnings.filterwarnings(
                "ignore",
                message=".*Trying to capture render frame",
                module=r"gymnasium\.wrappers\.rendering",
            )
        self.render_mode = render_mode
        settings = self.physics
        if physics is not None:
            if not isinstance(physics, dict):
                raise ValueError(
                    f"physics must be a dict of PhysicsSettings fields, got {physics!r}"
                )
            unknown = set(physics) - set(PhysicsSettings.__dataclass_fields__)
            if unknown:
                raise ValueError(
                    f"unknown physics settings {sorted(unknown)}; valid: "
                    f"{sorted(PhysicsSettings.__dataclass_fields__)}"
                )
            settings = settings.with_(**physics)
        settings.validate()
        self.settings = settings
        self.metadata = dict(self.metadata)
        # headless (no DISPLAY) the GUI is not offered; the X server itself is only probed for
        # render_mode="human" (above), never by an env that does not open a window
        if "human" in self.metadata["render_modes"] and display_problem(probe=False):
            self.metadata["render_modes"] = [
                m for m in self.metadata["render_modes"] if m != "human"
            ]
        self.world: World | None = None
        self._steps = 0
        self._last_obs = None
        self._frames = []  # rgb_array_list: frames captured since the last render() call
        self._frame_count = 0  # frame instants reached this episode
        self._wall_start = None  # human: wall-clock time of simulated time 0
        self._camera_world = None  # the world whose GUI camera was set
        self._action_bounds = None
        self._obs_cur = self._values = None  # the packed observation and its floats
        self._episode_steps = None  # truncation step of the current episode (None: no horizon)
        self._implausible = False
        self.contact_reading = None  # the main contact's reading (in_contact, normal_force, ...)
        self.log = EpisodeLog(self.log_columns)
        self._setup()
        self._declare_observation()

    # ------------------------------------------------------------------ hooks
    def _setup(self) -> None:
        """Once, after ``self.params`` is validated: models, the action space, constants."""

    def _build(self, options: dict) -> None:
        """Load the scene and set the task for this episode (the world was just reset)."""
        raise NotImplementedError

    def _apply_action(self, action: np.ndarray) -> None:
        raise NotImplementedError

    def _observe(self) -> dict:
        raise NotImplementedError

    def _reward_terms(self, obs: dict) -> dict:
        """The reward's named terms (weights applied); the reward is their sum, in order."""
        raise NotImplementedError

    def _terminated(self) -> bool:
        """The task's own termination rule (a blow-up is handled by the base)."""
        return False

    def _task_done(self) -> tuple[bool, bool]:
        """(terminated, truncated): :meth:`_terminated`, and truncation when the episode's
        duration (:meth:`episode_duration`) is reached."""
        n = self._episode_steps
        return self._terminated(), n is not None and self._steps >= n

    def episode_duration(self) -> float | None:
        """Simulated seconds after which the env truncates the current episode (None: no
        horizon). Default: the ``duration`` argument, where the env declares one."""
        return self.params.duration if "duration" in self.params else None

    def _contact_info(self) -> tuple[bool, float, float]:
        """(in_contact, normal force, penetration) of the main contact: ``self.contact_reading``
        (set by ``_observe``) where the env has one."""
        r = self.contact_reading
        return (False, 0.0, 0.0) if r is None else (r.in_contact, r.normal_force, r.penetration)

    def _is_success(self) -> bool:
        return False

    def _episode_metrics(self, unstable: bool) -> dict:
        return {"unstable": bool(unstable), "success": (not unstable) and self._is_success()}

    def _environment_params(self) -> dict:
        """The environment parameters this episode runs with (drawn or set at reset), reported
        apart from the metrics; empty where the task has none."""
        return {}

    def episode_length(self) -> int | None:
        """Control steps after which the env itself ends the current episode (its truncation;
        it may terminate earlier), or None where it has no horizon. Call after ``reset``: the
        length may depend on the reset options."""
        duration = self.episode_duration()
        return None if duration is None else self._steps_to(duration)

    @property
    def episode_step(self) -> int:
        """Control steps taken since the last ``reset``."""
        return self._steps

    def _steps_to(self, t_end: float) -> int:
        """Control steps until the world clock (physics steps x dt) reaches ``t_end`` within the
        1e-9 s tolerance of the envs' own time limits."""
        s = self.world.settings if self.world is not None else self.settings
        k, dt, end = s.steps_per_control, s.dt, t_end - 1e-9
        n = max(1, math.ceil(end / (k * dt)))
        while n > 1 and (n - 1) * k * dt >= end:
            n -= 1
        while n * k * dt < end:
            n += 1
        return n

    def episode_end_info(self, unstable: bool = False) -> dict:
        """The ``info`` entries of an episode's last step: ``episode_metrics`` of the episode so
        far and, where the task has them, ``episode_params``. ``step`` adds them when the env
        ends the episode; the wrapper of every registered id adds them when gymnasium's
        ``TimeLimit`` cuts it (see ``contactgym.registration``)."""
        info = {"episode_metrics": self._episode_metrics(unstable)}
        if self.max_contact_force is not None:
            info["episode_metrics"]["implausible_force"] = self._implausible
        params = self._environment_params()
        if self._condition_specs:
            params = {**params, "conditions": self.conditions.asdict()}
        if params:
            info["episode_params"] = params
        return info

    def _after_step(self, obs: dict) -> None:
        """Per-step logging for the episode metrics (``self.log.append(**row)``)."""

    @property
    def episode_log(self) -> dict:
        """The episode so far, ``{column: (N, ...) array}`` (see ``log_columns``), with what
        :meth:`_derived_log` adds."""
        return self._derived_log(self.log.arrays())

    def _derived_log(self, arrays: dict) -> dict:
        """Entries computed from the logged columns (errors, running indices, constants)."""
        return arrays

    def controller_context(self) -> dict:
        """What a baseline may know: robot model(s), control period, action scaling, the task's
        known quantities. Never the true unknown surface or environment parameters."""
        raise NotImplementedError

    # -------------------------------------------------------------- lifecycle
    def _new_world(self) -> World:
        if self.world is None or self.world.closed:
            self.world = World(self.settings, gui=self.render_mode == "human")
        else:
            self.world.reset()
        return self.world

    def _check_options(self, options) -> dict:
        return check_params(self._option_schema, options, "reset option", fill_defaults=False)

    # ------------------------------------------------------------- conditions
    def _nominal_conditions(self) -> Params:
        """What a designer knows of the conditions before an episode: the explicit arguments,
        else the profile's values (a drawn one: its range's nominal value)."""
        p = self.params
        out = {}
        for name, c in self._condition_specs.items():
            if p[name] is not None:
                out[name] = p[name]
            elif p.randomize and c.randomize is not None:
                out[name] = c.randomize.middle()
            else:
                out[name] = c.nominal(p.conditions)
        return Params(out)

    def _draw_conditions(self, options: dict, seed: int | None) -> Params:
        """This episode's conditions (see :mod:`contactgym.envs.conditions` for the order:
        reset option, argument, randomize draw, profile value), drawn in declaration order
        from the conditions' own generator (seeded with the reset's seed, so ``np_random``'s
        draws for the task are the same under every profile)."""
        if seed is not None or self._condition_rng is None:
            # a stream apart from np_random's, derived from the same seed
            self._condition_rng = np.random.default_rng(
                None if seed is None else [int(seed), _CONDITIONS_STREAM]
            )
        p, rng = self.params, self._condition_rng
        randomize = options.get("randomize", p.randomize)
        out = {}
        for name, c in self._condition_specs.items():
            if options.get(name) is not None:
                value = options[name]
            elif p[name] is not None:
                value = p[name]
            elif randomize and c.randomize is not None:
                value = c.randomize.draw(rng)
            else:
                value = c.value(p.conditions)
                if isinstance(value, Range):
                    value = value.draw(rng)
            out[name] = value
        return Params(out)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options = self._check_options(options)
        super().reset(seed=seed)
        if self._condition_specs:
            self.conditions = self._draw_conditions(options, seed)
        self._new_world()
        self._steps = 0
        self._implausible = False  # a contact force above max_contact_force this episode
        self.log.clear()
        self._build(options)
        self._episode_steps = self.episode_length()
        obs = self._pack_fields(self._observe())
        if not self._finite(obs):
            raise RuntimeError("the initial state is not finite; check the reset options")
        self._last_obs = obs
        in_contact, force, _ = self._contact_info()
        info = {
            "time": self.world.time,
            "in_contact": in_contact,
            "contact_force": force,
            "is_success": False,
            "unstable": False,
        }
        if self._condition_specs:
            info["conditions"] = self.conditions.asdict()
        if self.render_mode is not None:
            self._start_playback()
        return obs, info

    def _validate_action(self, action) -> np.ndarray | list:
        """The action as a float64 array (a list of floats where the env declares
        ``action_floats``): NaN/inf, a wrong shape or a non-numeric action raise ``ValueError``;
        a Box action outside its bounds is clipped (documented)."""
        bounds = self._action_bounds
        if (
            bounds is not None
            and type(action) is np.ndarray
            and action.shape == bounds[2]
            and action.dtype.kind == "f"
        ):
            # the usual input (a float array), checked on plain floats: where every entry has
            # the same bounds (the torque boxes) the extremes and a finite sum (NaN or inf make
            # it non-finite) are three C loops; else one comparison per entry (a NaN fails it
            # too). The floats of a float array are exactly those of its float64 copy
            values, uniform = action.tolist(), bounds[5]
            if uniform is not None:
                lo, hi = uniform
                if math.isfinite(sum(values)) and lo <= min(values) and max(values) <= hi:
                    return values if self.action_floats else action.astype(np.float64)
            else:
                for v, lo, hi in zip(values, bounds[3], bounds[4], strict=True):
                    if not lo <= v <= hi:
                        break
                else:
                    return values if self.action_floats else action.astype(np.float64)
        space = self.action_space
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be numeric, got {action!r}") from None
        if isinstance(space, spaces.Box):
            if a.shape != space.shape:
                raise ValueError(f"action has shape {a.shape}, expected {space.shape}")
            # a finite a.a proves every entry finite (one call); only otherwise look closer
            if not (a.ndim == 1 and math.isfinite(a @ a)) and not np.isfinite(a).all():
                raise ValueError(
                    f"action has non-finite entries (NaN or inf) at indices "
                    f"{np.flatnonzero(~np.isfinite(a)).tolist()}: {a.tolist()}"
                )
            if self._action_bounds is None:
                low, high = space.low.astype(np.float64), space.high.astype(np.float64)
                flat = space.shape if len(space.shape) == 1 else None  # fast path: 1-D only
                lows, highs = low.tolist(), high.tolist()
                uniform = None  # (low, high) where every entry has the same finite bounds
                if flat and len(set(lows)) == 1 and len(set(highs)) == 1:
                    if math.isfinite(lows[0]) and math.isfinite(highs[0]):
                        uniform = (lows[0], highs[0])
                self._action_bounds = (low, high, flat, lows, highs, uniform)
            low, high = self._action_bounds[:2]
            # documented behaviour: actions outside [low, high] are clipped (two ufuncs are
            # several times cheaper than np.clip on a 3-vector)
            a = np.minimum(np.maximum(a, low), high)
        return a.tolist() if self.action_floats else a

    def step(self, action):
        if self.world is None or self._last_obs is None:
            raise RuntimeError("call reset() before step()")
        a = self._validate_action(action)
        self._apply_action(a)
        self.world.step()
        self._steps += 1
        obs = self._pack_fields(self._observe())
        in_contact, force, depth = self._contact_info()
        unstable = (not self._sane(obs)) or depth > self.max_penetration
        bound = self.max_contact_force
        if bound is not None and not unstable and force > bound:
            unstable = self._implausible = True
        if unstable:
            # never leak NaN/inf: hold the last finite observation (a copy: the caller may
            # keep the previous step's arrays)
            obs = {k: np.array(v) for k, v in self._last_obs.items()}
            terms = {"unstable": -100.0}
            reward = -100.0
            terminated, truncated = True, False
        else:
            self._after_step(obs)
            terms = self._reward_terms(obs)
            reward = float(sum(terms.values()))
            terminated, truncated = self._task_done()
            self._last_obs = obs
        info = {
            "time": self.world.time,
            "in_contact": bool(in_contact),
            "contact_force": float(force) if math.isfinite(force) else 0.0,
            "is_success": bool(not unstable and self._is_success()),
            "unstable": bool(unstable),
            "reward_terms": terms,
        }
        if terminated or truncated:
            info.update(self.episode_end_info(unstable))
        if self.render_mode is not None:
            self._playback()
        return obs, reward, terminated, truncated, info

    def _sane(self, obs) -> bool:
        """Finite, within +-``max_abs_observation`` and inside the finite bounds of the fields: an
        observation that breaks these means the physics blew up. One loop over the packed floats
        (several times cheaper than ufuncs on a buffer this small); NaN fails the comparisons."""
        if obs is self._obs_cur:
            values = self._values
        else:
            values = [v for k, _ in self._field_layout for v in np.ravel(obs[k]).tolist()]
        if len(values) != len(self._bound_pairs):
            raise ValueError(f"observation has {len(values)} values, its fields {self._n_values}")
        # every float within +-max_abs_observation: a finite sum (a NaN or inf makes it NaN or
        # inf; n values below 1e6 cannot overflow) and the extremes (three C loops, not one
        # Python loop), unless every float has tighter bounds; then the entries whose field
        # has tighter finite bounds (the comparisons fail for NaN)
        m = self.max_abs_observation
        if self._loose_bounds and not (
            math.isfinite(sum(values)) and -m <= min(values) and max(values) <= m
        ):
            return False
        for i, lo, hi in self._tight_bounds:
            if not lo <= values[i] <= hi:
                return False
        return True

    # ------------------------------------------------------ packed observations
    def _declare_observation(self) -> None:
        """The Dict observation space of ``observation_fields`` and its packed layout: each
        entry's slice of one float64 buffer, in the space's (sorted) key order, and the bounds
        ``_sane`` checks per float."""
        if not self.observation_fields:
            raise TypeError(f"{type(self).__name__} declares no observation_fields")
        self.observation_space = spaces.Dict(
            {
                f.key: spaces.Box(*f.bounds(self), shape=(f.size,), dtype=np.float64)
                for f in self.observation_fields
            }
        )
        m = self.max_abs_observation
        slices, pairs, start = [], [], 0
        for key, box in self.observation_space.spaces.items():
            slices.append((key, slice(start, start + box.shape[0])))
            start += box.shape[0]
            low, high = np.maximum(box.low, -m).tolist(), np.minimum(box.high, m).tolist()
            pairs += zip(low, high, strict=True)
        self._obs_slices = tuple(slices)
        self._field_layout = tuple((k, sl.stop) for k, sl in slices)
        self._bound_pairs = pairs
        self._n_values = len(pairs)
        #: (index, low, high) of the floats whose bounds are tighter than +-max_abs_observation
        self._tight_bounds = tuple(
            (i, lo, hi) for i, (lo, hi) in enumerate(pairs) if lo > -m or hi < m
        )
        #: whether some float has only the +-max_abs_observation bounds
        self._loose_bounds = len(self._tight_bounds) < len(pairs)

    def _pack_fields(self, values: dict) -> dict:
        """The observation of ``_observe``'s values by field key (floats, sequences or arrays of
        each field's size): one float64 buffer, the Dict entries views into it. A missing, extra
        or wrongly sized entry raises ``ValueError`` naming the field."""
        flat: list = []
        append, extend = flat.append, flat.extend
        try:
            for key, end in self._field_layout:
                v = values[key]
                t = type(v)
                if t is float:
                    append(v)
                elif t is list or t is tuple:
                    extend(v)
                elif t is np.ndarray:
                    extend(v.tolist() if v.ndim == 1 else np.ravel(v).tolist())
                else:
                    extend(np.ravel(np.asarray(v, dtype=np.float64)).tolist())
                if len(flat) != end:
                    self._explain_fields(values)
        except KeyError:
            raise ValueError(f"_observe returned no value for observation field {key!r}") from None
        if len(values) != len(self._field_layout):
            self._explain_fields(values)
        self._values = flat
        buffer = np.array(flat, dtype=np.float64)
        self._obs_cur = obs = {k: buffer[sl] for k, sl in self._obs_slices}
        return obs

    def _explain_fields(self, values: dict) -> None:
        """The ValueError naming the entry of ``values`` that does not fit the fields."""
        extra = sorted(set(values) - {k for k, _ in self._field_layout})
        if extra:
            raise ValueError(f"_observe returned undeclared observation entries {extra}")
        for f in self.observation_fields:
            n = np.size(values.get(f.key, ()))
            if f.key in values and n != f.size:
                raise ValueError(f"observation field {f.key!r} got {n} values, declared {f.size}")

    @staticmethod
    def _finite(obs) -> bool:
        if isinstance(obs, dict):
            return all(np.all(np.isfinite(v)) for v in obs.values())
        return bool(np.all(np.isfinite(obs)))

    # ----------------------------------------------------------------- render
    def _start_playback(self) -> None:
        """At reset (render_mode set): restart the playback clock and take the first frame."""
        if not (math.isfinite(self.playback_speed) and self.playback_speed > 0):
            raise ValueError(f"playback_speed must be positive, got {self.playback_speed!r}")
        self._frames = []
        self._frame_count = 0
        self._wall_start = None
        if self.render_mode == "human" and self._camera_world is not self.world:
            self.world.set_gui_camera(self.camera["eye"], self.camera["target"])
            self._camera_world = self.world
        self._playback()

    def _playback(self) -> None:
        """After reset and every step (render_mode set): pace the GUI, or capture the frames of
        the frame instants reached (one frame per ``playback_speed / render_fps`` s of simulated
        time; the first step at or past an instant shows it)."""
        t = self.world.time
        if self.render_mode == "human":
            self._pace(t)
        elif self.render_mode == "rgb_array_list":
            spacing = self.playback_speed / self.metadata["render_fps"]
            due = int(t / spacing + 1e-6) + 1 - self._frame_count  # instants 0, spacing, ...
            if due > 0:
                self._frames += [self._render_frame()] * due
                self._frame_count += due

    def _pace(self, t: float) -> None:
        """Hold the GUI to ``playback_speed`` simulated seconds per wall-clock second; more than
        0.25 s behind (a slow step, a paused window), restart the clock instead of rushing."""
        now = _time.perf_counter()
        target = t / self.playback_speed
        if self._wall_start is None or now - self._wall_start - target > 0.25:
            self._wall_start = now - target
            return
        wait = self._wall_start + target - now
        if wait > 0:
            _time.sleep(wait)

    def render(self):
        """The frame(s) of ``render_mode`` (see the class docstring): an (H, W, 3) uint8 array
        for "rgb_array", the list of frames since the last call for "rgb_array_list", None for
        "human" (the GUI draws itself) and when no render mode was set."""
        if self.render_mode is None or self.render_mode == "human":
            return None
        if self.world is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "rgb_array":
            return self._render_frame()
        frames, self._frames = self._frames, []
        return frames

    def _render_frame(self) -> np.ndarray:
        w, h = self.render_size
        cam = self.camera
        return self.world.camera_image(cam["eye"], cam["target"], cam["up"], w, h)

    def close(self):
        if self.world is not None:
            self.world.close()
            self.world = None
        self._last_obs = None

    # --------------------------------------------------------------- pickling
    def __getstate__(self):
        """A pickled env carries its constructor arguments; unpickling builds a fresh env
        (call ``reset`` on it), which is what vector envs need."""
        return {"init_args": self._init_args}

    def __setstate__(self, state):
        args, kwargs = state["init_args"]
        self._init_args = (args, kwargs)
        self.__init__(*args, **kwargs)


def torque_action_space(n: int) -> spaces.Box:
    """Joint torques normalised to [-1, 1] (multiplied by the robot's torque limits)."""
    return spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)


def vector_box(n: int, low=-np.inf, high=np.inf) -> spaces.Box:
    return spaces.Box(low, high, shape=(n,), dtype=np.float64)


def resolve_factory(path: str):
    return _resolve(path)
