"""Write the README's picture strips: ``docs/media/<Env>.png`` for every env.

    python scripts/make_media.py [--env ID ...] [--frames 6] [--out docs/media] [--videos DIR]

Each env runs one episode with one of its analytic baselines under gymnasium's ``RecordVideo``
(``render_mode="rgb_array_list"``: a frame every ``playback_speed / render_fps`` seconds of
simulated time). The clip is read back and ``--frames`` frames spread evenly over it are laid
side by side at half size, each marked with its simulated time and contact force. ``--videos
DIR`` keeps the clips (mp4, 30 fps). Needs moviepy (``pip install -e ".[video]"``); takes about a
minute.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from PIL import Image, ImageDraw

import contactgym

#: env id -> (baseline, env kwargs, reset options) of the recorded episode
EPISODES = {
    "contactgym/SurfaceTracking-v0": ("adaptive", {}, {"scenario": "circle"}),
    "contactgym/Teleoperation-v0": ("paper", {}, {}),
    "contactgym/CooperativeGrasp-v0": ("observer", {}, {}),
    # the impact and its transient are over within 50 ms (the quick evaluation's episode)
    "contactgym/Impact-v0": ("mass_switching", {"duration": 0.05}, {}),
    "contactgym/ArmImpact-v0": ("mass_switching", {"duration": 0.05}, {}),
    "contactgym/CartesianRegulation-v0": ("pascal", {}, {}),
}


def record(env_id: str, folder: Path):
    """One episode of ``env_id`` under RecordVideo: the clip's path, the playback speed and the
    (time, contact force) of every step."""
    baseline, kwargs, options = EPISODES[env_id]
    name = env_id.split("/")[1]
    env = gym.wrappers.RecordVideo(
        gym.make(env_id, render_mode="rgb_array_list", **kwargs),
        str(folder),
        episode_trigger=lambda episode: True,
        name_prefix=name,
    )
    obs, info = env.reset(seed=0, options=options)
    policy = contactgym.make_baseline(env, baseline)
    policy.reset(seed=0)
    log = [(info["time"], info["contact_force"])]
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        log.append((info["time"], info["contact_force"]))
        if terminated or truncated:
            break
    speed, fps = env.unwrapped.playback_speed, env.metadata["render_fps"]
    env.close()  # writes the clip
    return folder / f"{name}-episode-0.mp4", speed / fps, np.array(log)


def strip(clip_path: Path, spacing: float, log: np.ndarray, frames: int) -> Image.Image:
    """``frames`` frames of the clip, evenly spread, side by side at half size, each marked with
    its simulated time (frame k shows the first step at or after k ``spacing``) and, where the
    episode has contact, the contact force then."""
    from moviepy import VideoFileClip

    with VideoFileClip(str(clip_path)) as clip:
        count = int(round(clip.duration * clip.fps))
        picks = np.round(np.linspace(0, count - 1, frames)).astype(int)
        # the middle of each frame's display interval, so rounding cannot pick a neighbour
        images = [Image.fromarray(clip.get_frame((k + 0.5) / clip.fps)) for k in picks]
    w, h = images[0].width // 2, images[0].height // 2
    band = 12  # a white band above each frame for its label
    out = Image.new("RGB", (w * frames + 2 * (frames - 1), h + band), "white")
    draw = ImageDraw.Draw(out)
    contact = log[:, 1].max() > 0
    for i, (image, k) in enumerate(zip(images, picks, strict=True)):
        step = min(np.searchsorted(log[:, 0], k * spacing - 1e-12), len(log) - 1)
        t, force = log[step]
        label = f"t = {t * 1e3:.0f} ms" if t < 1.0 else f"t = {t:.1f} s"
        if contact:
            label += f", F = {force:.0f} N"
        x = i * (w + 2)
        draw.text((x + 2, 0), label, fill=(40, 40, 40))
        out.paste(image.resize((w, h), Image.LANCZOS), (x, band))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", nargs="+", default=list(EPISODES), choices=list(EPISODES))
    parser.add_argument("--frames", type=int, default=6, help="frames per strip")
    parser.add_argument("--out", type=Path, default=Path("docs/media"))
    parser.add_argument("--videos", type=Path, help="keep the mp4 clips in this folder")
    args = parser.parse_args(argv)
    if args.frames < 1:
        parser.error("--frames must be at least 1")
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for env_id in args.env:
            start = time.perf_counter()
            folder = (args.videos or Path(tmp)) / env_id.split("/")[1]
            clip, spacing, log = record(env_id, folder)
            path = args.out / f"{env_id.split('/')[1]}.png"
            strip(clip, spacing, log, args.frames).save(path, optimize=True)
            print(
                f"{env_id}: {path} ({path.stat().st_size / 1e3:.0f} kB), "
                f"{time.perf_counter() - start:.0f} s"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
