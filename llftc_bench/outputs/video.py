"""Videos of episodes from the robot's head camera (``--video``).

:class:`HeadCamera` reads RGB frames from Fetch's head camera (ManiSkill's ``fetch_head``
sensor, 128 x 128, mounted on ``head_camera_link``). The sensor exists only in an
:class:`~llftc_bench.env.llftc_env.LLfTCEnv` built with ``render=True`` (SAPIEN's CPU
renderer, ``render_backend="cpu"``; about 20 to 45 ms a frame on llvmpipe, plus about
1.5 s for the first frame of a scene), so runs without ``--video`` build no camera and
render nothing.

:class:`EpisodeVideo` collects one frame after the reset and one after every executed
action (pass :meth:`EpisodeVideo.on_step` as ``run_episode``'s ``on_step``) and writes an
MP4 (H.264 through imageio-ffmpeg) or, when no ffmpeg can be loaded, a GIF.
:class:`TestVideos` is the trainer's ``test_hook``: a video of each test episode of the
chosen policies, named by :func:`video_name`. Rendering
reads the simulator's poses and does not change them: a run's numbers are the same with
and without ``--video``.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from torchrl.envs import EnvBase

from llftc_bench.env.llftc_env import LLfTCEnv, base_of
from llftc_bench.protocol.schedule import TestStep
from llftc_bench.protocol.trainer import TaskSlot

#: ManiSkill's name of Fetch's head camera sensor
HEAD_SENSOR = "fetch_head"


class HeadCamera:
    """RGB frames (H, W, 3) uint8 from ``env``'s head camera."""

    def __init__(self, env: EnvBase):
        env = base_of(env)  # an LLfTCEnv, or a TransformedEnv around one
        sensors = env.sim_env.scene.sensors  # ManiSkill's public sensor table (uid -> sensor)
        if HEAD_SENSOR not in sensors:
            raise ValueError(f"the env of scene {env.layout.name!r} has no {HEAD_SENSOR!r} camera "
                             f"(sensors: {sorted(sensors)}); build it with LLfTCEnv(..., render=True)")
        self.env = env
        self.sensor = sensors[HEAD_SENSOR]

    def frame(self) -> np.ndarray:
        self.env.sim_env.scene.update_render()  # copy the PhysX poses into the renderer
        self.sensor.capture()
        return self.sensor.get_obs(rgb=True)["rgb"][0].cpu().numpy()


class EpisodeVideo:
    """Frames of one episode, written to ``path`` by :meth:`write`.

    Args:
        camera: where the frames come from.
        path: the target file; ``.mp4`` (a ``.gif`` is written instead when ffmpeg is missing).
        fps: frames (actions) per second of the video.
    """

    def __init__(self, camera: HeadCamera, path: Path, fps: int = 4):
        _imageio()  # before the episode: a missing package stops the run here, not after rendering
        self.camera, self.path, self.fps = camera, Path(path), fps
        self.frames: list[np.ndarray] = []

    def on_step(self, env: LLfTCEnv, actions: int) -> None:
        """``run_episode``'s hook: take a frame; never stops the episode."""
        self.frames.append(self.camera.frame())

    def finish(self) -> None:
        """The trainer's end-of-episode hook: :meth:`write`."""
        self.write()

    def write(self) -> Path:
        """Write the video atomically (temporary file, then rename); returns its path."""
        imageio = _imageio()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        frames = self.frames or [self.camera.frame()]
        path = self.path
        tmp = path.with_name(path.stem + ".tmp" + path.suffix)
        try:
            import imageio_ffmpeg  # noqa: F401 - only to know whether MP4 can be written

            # 128 x 128 frames are multiples of 16: no resizing by imageio's macro blocks
            imageio.mimwrite(tmp, frames, fps=self.fps, codec="libx264", quality=7, macro_block_size=16)
        except (ImportError, RuntimeError, OSError):
            path = path.with_suffix(".gif")
            tmp = path.with_name(path.stem + ".tmp.gif")
            imageio.mimwrite(tmp, frames, duration=1000 / self.fps, loop=0)
        os.replace(tmp, path)
        return path


def video_name(slots: list[TaskSlot], step: TestStep, test_episodes: int) -> str:
    """``<row>-<scene>-<policy>[-<i>].mp4`` of a test step (the task number is added to
    the scene when a scene occurs twice in the task order; ``-<i>`` with several test
    episodes per cell)."""
    scene = slots[step.task].scene
    if sum(s.scene == scene for s in slots) > 1:
        scene = f"{scene}{step.task + 1}"
    i = f"-{step.i}" if test_episodes > 1 else ""
    return f"{step.row.key}-{scene}-{step.policy}{i}.mp4"


class TestVideos:
    """The trainer's ``test_hook``: an :class:`EpisodeVideo` of every test episode of
    ``policies`` into ``folder`` (the envs must be built with ``render=True``)."""

    __test__ = False  # not a pytest class

    def __init__(self, slots: list[TaskSlot], folder: Path, policies: tuple[str, ...], test_episodes: int):
        self.slots, self.folder, self.policies, self.test_episodes = slots, Path(folder), policies, test_episodes

    def __call__(self, step: TestStep) -> EpisodeVideo | None:
        if step.policy not in self.policies:
            return None
        return EpisodeVideo(HeadCamera(self.slots[step.task].env),
                            self.folder / video_name(self.slots, step, self.test_episodes))


def _imageio():
    """``imageio.v2``, or an ImportError that names the extra to install."""
    try:
        import imageio.v2 as imageio
    except ImportError as e:
        raise ImportError(f"--video needs the imageio package ({e}); install it with "
                          "pip install 'llftc_bench[video]', or run without --video") from e
    return imageio
