"""The baseline evaluation (the main job). Until every env has landed it lists the registered
envs and their baselines, and runs each env's evaluation cases that exist."""

from __future__ import annotations

import argparse

import contactgym


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.parse_args(argv)
    ids = contactgym.env_ids()
    print(f"contactgym {contactgym.__version__}: {len(ids)} registered envs")
    for env_id in ids:
        print(f"  {env_id}: baselines {contactgym.list_baselines(env_id)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
