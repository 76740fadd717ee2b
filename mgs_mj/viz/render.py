"""Off-screen video of a finished run: the swing arm (or IMU base) and a close-up of the housing.

Frames are re-created from a run directory (:func:`mgs_mj.io.runs.write_run`): ``trace.npz``
gives the state at the trace rate (drive angle, weight angle phi, spring end beta, rotor
angle alpha, ratchet edge, cumulative load energy), interpolated to each frame's time and
written into the scene's joints (``arm_pivot`` or ``base_yaw``, ``weight_hinge``,
``barrel_hinge`` = beta, ``rotor_hinge`` = alpha) before ``mj_forward`` and an off-screen
render; the recording's load voltage drives the overlay (voltage, power, harvested energy,
rectifier state, spring wind). The IMU trace holds no base translation, so the wrist scene
shows the housing turning in place.

GL is headless: OSMesa (``MUJOCO_GL=osmesa``), or EGL when libOSMesa is missing, bound
before mujoco makes a context. :class:`RunRenderer` is a context manager that closes its
renderer, so nothing is left for the interpreter's teardown.
"""

from __future__ import annotations

import ctypes.util
import importlib
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.physics import layout
from mgs_mj.viz.labels import ViewLabels
from mgs_mj.viz.overlay import Overlay
from mgs_mj.viz.trace import RunTrace

CAMERAS = ("overview", "closeup", "both")
MSAA_SAMPLES = 0
"""Off-screen multisampling: 4x (MuJoCo's default) doubles the frame time under software GL."""
SLOWMO_MARGIN_S = 0.1
"""Slow motion covers each spring jump from this long before its start to this long after its end [s]."""
PANEL_FRAC = 0.3
"""Share of the frame height taken by the overlay panel under the camera views (at least 100 px or 45 %)."""

_OFF = ("disable", "disabled", "off", "false", "0")


class RenderUnavailable(RuntimeError):
    """No headless OpenGL: rendering is disabled (``MUJOCO_GL``) or no backend loads."""


def gl_backend() -> str:
    """The GL backend to render with: ``MUJOCO_GL`` when set, else osmesa, else egl."""
    env = os.environ.get("MUJOCO_GL", "").strip().lower()
    if env in _OFF:
        raise RenderUnavailable(f"rendering is disabled (MUJOCO_GL={env})")
    if env:
        return env
    for backend, lib in (("osmesa", "OSMesa"), ("egl", "EGL")):
        if ctypes.util.find_library(lib):
            return backend
    raise RenderUnavailable("no headless OpenGL: install libosmesa6 (or Mesa's libegl1)")


def bind_gl() -> None:
    """Point mujoco's renderer at the headless backend.

    mujoco picks its GL context class when it is first imported, from ``MUJOCO_GL``; when
    that happened before the variable was set (any earlier ``import mujoco``), the class
    is replaced here, before the first context is made.
    """
    backend = gl_backend()
    os.environ["MUJOCO_GL"] = backend
    from mujoco.rendering.classic import gl_context

    try:
        gl_context.GLContext = importlib.import_module(f"mujoco.{backend}").GLContext
    except (ImportError, OSError, AttributeError) as exc:
        raise RenderUnavailable(f"cannot load the {backend} GL backend: {exc}") from exc


def slowmo_windows(jumps: np.ndarray, margin_s: float = SLOWMO_MARGIN_S) -> np.ndarray:
    """(start, end) [s] of the slow-motion span around each jump."""
    jumps = np.asarray(jumps).reshape(-1, layout.J_SIZE)
    return np.column_stack([jumps[:, layout.J_T0] - margin_s, jumps[:, layout.J_T1] + margin_s])


def frame_times(t_lo: float, t_hi: float, fps: float, jumps: np.ndarray | None = None,
                slowmo: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Simulated time [s] of each video frame over [t_lo, t_hi), and whether it is slow motion.

    Frames are 1/fps of simulated time apart, and 1/(fps * slowmo) apart inside the
    slow-motion span of a jump (:func:`slowmo_windows`).
    """
    windows = slowmo_windows(jumps) if jumps is not None and slowmo != 1.0 else np.zeros((0, 2))
    times, slow, t = [], [], float(t_lo)
    while t < t_hi - 1e-9:
        s = bool(np.any((windows[:, 0] <= t) & (t < windows[:, 1])))
        times.append(t)
        slow.append(s)
        t += 1.0 / (fps * slowmo) if s else 1.0 / fps
    return np.array(times), np.array(slow, dtype=bool)


class RunRenderer:
    """Composite frames of a run: camera view(s) above an overlay panel.

    ``camera`` is "overview" (the rig), "closeup" (the housing: weight, spring barrel,
    rotor) or "both" side by side. Use as a context manager (or call :meth:`close`).
    """

    def __init__(self, run: RunTrace, width: int = 640, height: int = 480, camera: str = "both",
                 span: tuple[float, float] | None = None):
        import mujoco

        from mgs_mj.sim.model import load_model

        _check_size(width, height)
        if camera not in CAMERAS:
            raise ValueError(f"unknown camera {camera!r}; choose one of {', '.join(CAMERAS)}")
        self.run, self.width, self.height = run, width, height
        self.panel_height = 2 * round(max(PANEL_FRAC * height, min(100, 0.45 * height)) / 2)
        self.view_height = height - self.panel_height
        cams = ("overview", "closeup") if camera == "both" else (camera,)
        self._view_w = width // len(cams)
        m = load_model(run.scene, run.params, 5e-4)
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, self._view_w)
        m.vis.global_.offheight = max(m.vis.global_.offheight, self.view_height)
        m.vis.quality.offsamples = MSAA_SAMPLES
        self._m, self._d = m, mujoco.MjData(m)
        drive = "arm_pivot" if run.scene == "benchtop" else "base_yaw"
        self._qadr = {key: int(m.joint(name).qposadr[0]) for key, name in
                      (("drive_rad", drive), ("phi_rad", "weight_hinge"), ("beta_rad", "barrel_hinge"),
                       ("alpha_rad", "rotor_hinge"))}
        self._cams = [(_camera(m, name), i * self._view_w) for i, name in enumerate(cams)]
        self._labels = ViewLabels(m, run.scene, max(9, min(14, self.view_height // 28)))
        self._overlay = Overlay(run, width, self.panel_height, span or (0.0, run.t_end))
        bind_gl()
        try:
            self._renderer = mujoco.Renderer(m, self.view_height, self._view_w)
        except (RuntimeError, ImportError, OSError) as exc:
            raise RenderUnavailable(f"cannot create an off-screen GL context ({gl_backend()}): {exc}") from exc
        # Shadow and reflection passes cost 2-5x the frame under software GL and add little here.
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            self._renderer.scene.flags[flag] = False

    def __enter__(self) -> RunRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Free the GL context (idempotent)."""
        self._renderer.close()

    def frame(self, t: float, dt: float, slowmo: float = 1.0) -> np.ndarray:
        """The (height, width, 3) uint8 frame at simulated time ``t`` [s].

        ``dt`` [s] is the simulated time since the previous frame (the overlay's power
        is the mean over it); ``slowmo`` > 1 marks the frame as slow motion in the overlay.
        """
        import mujoco

        state = self.run.at(t)
        for key, adr in self._qadr.items():
            self._d.qpos[adr] = state[key]
        mujoco.mj_forward(self._m, self._d)
        out = np.empty((self.height, self.width, 3), dtype=np.uint8)
        for cam, x0 in self._cams:
            self._renderer.update_scene(self._d, camera=cam)
            view = out[:self.view_height, x0:x0 + self._view_w]
            view[:] = self._renderer.render()
            if isinstance(cam, str):
                self._labels.draw(view, self._m, self._d, int(self._m.camera(cam).id), closeup=cam == "closeup")
        out[self.view_height:] = self._overlay.draw(t, dt, state, slowmo)
        return out


def _camera(m: Any, name: str) -> Any:
    """A scene camera by name, or a free camera framing the model when the scene has none."""
    import mujoco

    if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, name) >= 0:
        return name
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = m.stat.center
    cam.distance, cam.azimuth, cam.elevation = 1.8 * m.stat.extent, 90.0, -35.0
    return cam


def _check_size(width: int, height: int) -> None:
    for name, v in (("width", width), ("height", height)):
        if not isinstance(v, (int, np.integer)) or v < 64 or v > 4096 or v % 2:
            raise ValueError(f"{name} must be an even number of pixels in 64..4096, got {v}")


@dataclass(frozen=True)
class VideoInfo:
    """What :func:`render_run_video` wrote: ``n_frames`` frames of ``span_s`` simulated time."""

    path: Path
    n_frames: int
    width: int
    height: int
    fps: float
    span_s: tuple[float, float]
    wall_s: float


def render_run_video(run_dir: str | Path, out_path: str | Path | None = None, *, width: int = 640,
                     height: int = 480, fps: float = 30.0, start: float | None = None, end: float | None = None,
                     slowmo: float = 1.0, camera: str = "both",
                     progress: Callable[[float], None] | None = None) -> VideoInfo:
    """Render a finished run to an mp4 (libx264) or GIF.

    Args:
        run_dir: a run directory (mgs-recording/1 + summary.json + trace.npz).
        out_path: ``.mp4`` or ``.gif`` (default ``RUN_DIR/video.mp4``).
        width, height: frame size [px], even.
        fps: video frame rate [1/s].
        start, end: simulated time span [s] (default: the whole run).
        slowmo: slow-motion factor around spring jumps (1 = real time throughout).
        camera: "overview", "closeup" or "both".
        progress: called with the completed fraction.
    """
    import time

    run = RunTrace.load(run_dir)
    out = Path(out_path) if out_path is not None else run.path / "video.mp4"
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"output {out} must end in .mp4 or .gif")
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be > 0, got {fps}")
    if not (np.isfinite(slowmo) and slowmo >= 1):
        raise ValueError(f"slow-motion factor must be >= 1, got {slowmo}")
    t_lo = 0.0 if start is None else float(start)
    t_hi = run.t_end if end is None else float(end)
    if not 0 <= t_lo < t_hi <= run.t_end + 1e-9:
        raise ValueError(f"time span {t_lo:g}..{t_hi:g} s must lie within the run's 0..{run.t_end:g} s")
    times, slow = frame_times(t_lo, t_hi, fps, run.jumps, slowmo)
    out.parent.mkdir(parents=True, exist_ok=True)
    part = out.with_name(f".{out.stem}.part{out.suffix}")
    wall = time.perf_counter()
    with RunRenderer(run, width, height, camera, span=(t_lo, t_hi)) as renderer, \
            _writer(part, fps) as writer:
        prev = t_lo - 1.0 / fps
        for i, t in enumerate(times):
            writer.append_data(renderer.frame(float(t), float(t - prev), slowmo if slow[i] else 1.0))
            prev = t
            if progress is not None and (i % 10 == 9 or i == times.size - 1):
                progress((i + 1) / times.size)
    part.replace(out)
    return VideoInfo(out, int(times.size), width, height, fps, (t_lo, t_hi), time.perf_counter() - wall)


def _writer(path: Path, fps: float) -> Any:
    """An imageio writer: H.264 for .mp4 (any even size), looping GIF otherwise."""
    import imageio.v2 as iio

    if path.suffix.lower() == ".mp4":
        return iio.get_writer(path, fps=fps, codec="libx264", macro_block_size=2, ffmpeg_log_level="error",
                              ffmpeg_params=["-preset", "veryfast"])
    return iio.get_writer(path, mode="I", duration=1000.0 / fps, loop=0)


def add_cli(subparsers: Any) -> None:
    """``mgs-mj render RUN_DIR``: the video of a finished run."""
    p = subparsers.add_parser("render", help="off-screen video (mp4 or GIF) of a finished run")
    p.add_argument("run_dir", type=Path, help="run directory (written by mgs-mj bench/imu)")
    p.add_argument("--out", type=Path, help="output .mp4 or .gif (default RUN_DIR/video.mp4)")
    p.add_argument("--width", type=int, default=640, help="frame width [px], even (640)")
    p.add_argument("--height", type=int, default=480, help="frame height [px], even (480)")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second (30)")
    p.add_argument("--start", type=float, default=None, help="first simulated time [s] (0)")
    p.add_argument("--end", type=float, default=None, help="last simulated time [s] (end of run)")
    p.add_argument("--slowmo", type=float, default=1.0, help="slow-motion factor around spring jumps (1 = none)")
    p.add_argument("--camera", choices=CAMERAS, default="both", help="overview, closeup or both (both)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_render)


def _cmd_render(args: Any) -> int:
    from mgs_mj.progress import Progress

    try:
        info = render_run_video(args.run_dir, args.out, width=args.width, height=args.height, fps=args.fps,
                                start=args.start, end=args.end, slowmo=args.slowmo, camera=args.camera,
                                progress=Progress("render", enabled=not args.quiet))
    except RenderUnavailable as exc:
        raise ValueError(f"cannot render: {exc}") from exc
    print(f"wrote {info.path}: {info.n_frames} frames {info.width}x{info.height} at {info.fps:g} fps "
          f"({info.n_frames / info.fps:.1f} s of video, simulated {info.span_s[0]:g}..{info.span_s[1]:g} s) "
          f"in {info.wall_s:.1f} s ({1e3 * info.wall_s / max(info.n_frames, 1):.1f} ms/frame)")
    return 0
