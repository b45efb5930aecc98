"""Ray integrations: a quiet Ray start for sweeps and parallel evaluation, and RLlib env ids.

Needs the ``distributed`` extra (``pip install "contactgym[distributed]"``, i.e. ``ray[tune]``).

- :func:`init_ray` starts a local Ray instance on this machine's cores, bound to the loopback
  interface, or joins the cluster at ``address``; either way without usage statistics, banners
  or the workers' console output.
- :func:`register_rllib` registers every contactgym id with ``ray.tune.register_env``, so an
  RLlib config can name it: ``PPOConfig().environment("contactgym/Impact-v0", env_config={...})``
  (``env_config`` holds the ``gymnasium.make`` keyword arguments). RLlib itself is optional:
  RLlib 2.61 pins gymnasium 1.2.2, older than the gymnasium this project is tested with.
"""

from __future__ import annotations

import logging
import os

import gymnasium as gym

import contactgym


def _import_ray():
    try:
        import ray
    except ImportError:
        raise ImportError(
            'Ray is not installed: pip install "contactgym[distributed]" (or "ray[tune]")'
        ) from None
    return ray


def quiet_ray_env(local: bool) -> None:
    """Environment variables Ray reads when it is imported; call before the first ``import ray``.

    Turns off usage statistics and Tune's banners and tables (the callers print a line per
    trial). ``local``: bind every Ray server of the instance this process starts to the loopback
    interface (on Linux Ray otherwise listens on the address other machines reach it by).
    """
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")
    if local:
        # Ray's switch for "no cluster, this machine only": the node address becomes 127.0.0.1
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")


def init_ray(address: str | None = None):
    """Start Ray on this machine (``address`` None) or join the cluster at ``address``.

    Args:
        address: ``"HOST:PORT"`` of a running cluster's head (``ray start --head``), or None for
            a local instance with this machine's cores that ends with this process. A loopback
            HOST (127.0.0.1, localhost) means a head started on this machine's loopback
            interface (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 ray start --head
            --node-ip-address 127.0.0.1``); this process then stays on loopback too.

    Returns:
        The ``ray`` module, initialised (an already initialised Ray is left as it is).
    """
    host = (address or "").rpartition(":")[0].strip("[]")
    quiet_ray_env(local=address is None or host in ("127.0.0.1", "localhost", "::1"))
    ray = _import_ray()
    if not ray.is_initialized():
        local = {} if address else {"include_dashboard": False}
        ray.init(
            address=address,
            logging_level=logging.ERROR,
            log_to_driver=False,
            **local,
        )
    return ray


def _env_creator(env_id: str, flatten: bool):
    def make(env_config=None):
        # RLlib hands an EnvContext (a dict that also carries worker_index, ...)
        env = gym.make(env_id, **dict(env_config or {}))
        return gym.wrappers.FlattenObservation(env) if flatten else env

    return make


def register_rllib(env_ids: list[str] | None = None, flatten: bool = True) -> list[str]:
    """Register contactgym ids with ``ray.tune.register_env`` (RLlib looks env names up there).

    Needs only ``ray.tune`` (RLlib itself is optional). Each id's creator calls
    ``gymnasium.make(id, **env_config)``.

    Args:
        env_ids: the ids to register (default: every registered contactgym id).
        flatten: wrap each env in ``gymnasium.wrappers.FlattenObservation``: RLlib's default
            models take one ``Box`` observation, the envs observe a ``Dict`` (the flat vector
            holds its keys in sorted order).

    Returns:
        The registered ids.

    Raises:
        ValueError: for an id that is not a contactgym id.
        ImportError: without Ray.
    """
    known = contactgym.env_ids()
    ids = list(known if env_ids is None else env_ids)
    for env_id in ids:
        if env_id not in known:
            raise ValueError(f"unknown env id {env_id!r}; registered: {known}")
    _import_ray()
    from ray.tune import register_env

    for env_id in ids:
        register_env(env_id, _env_creator(env_id, flatten))
    return ids


__all__ = ["init_ray", "quiet_ray_env", "register_rllib"]
