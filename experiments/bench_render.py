"""Rendering speed: ms per 640x480 frame and the wall time of a 10-s clip at 30 fps.

Targets (issue 5): <= 50 ms per 640x480 frame; a 10-s, 30-fps clip in under a minute.
The baseline, measured in the same run, is a bare ``mujoco.Renderer`` frame of the same
scene with MuJoCo's default visual settings (shadows, reflections), no overlay.

    python experiments/bench_render.py [--frames 60] [--clip-s 10]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from mgs_mj.io.runs import write_run
from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.sim.simulate import run
from mgs_mj.viz.render import RunRenderer, bind_gl, gl_backend, render_run_video
from mgs_mj.viz.trace import RunTrace

W, H = 640, 480


def baseline_ms(trace: RunTrace, frames: int) -> float:
    """ms per frame of a bare default mujoco.Renderer of the overview camera, arm moving."""
    from mgs_mj.sim.model import load_model

    m = load_model("benchtop", trace.params, 5e-4)
    d = mujoco.MjData(m)
    adr = int(m.joint("arm_pivot").qposadr[0])
    times = np.linspace(0.0, trace.t_end, frames)
    drive = trace.at(times)["drive_rad"]
    bind_gl()
    with mujoco.Renderer(m, H, W) as r:
        r.update_scene(d, camera="overview")
        r.render()
        t0 = time.perf_counter()
        for q in drive:
            d.qpos[adr] = q
            mujoco.mj_forward(m, d)
            r.update_scene(d, camera="overview")
            r.render()
        return 1e3 * (time.perf_counter() - t0) / frames


def frame_ms(trace: RunTrace, camera: str, frames: int) -> float:
    """ms per composite frame (camera views + overlay) of RunRenderer."""
    times = np.linspace(0.0, trace.t_end, frames, endpoint=False)
    with RunRenderer(trace, W, H, camera) as r:
        r.frame(0.0, 1 / 30)
        t0 = time.perf_counter()
        for t in times:
            r.frame(float(t), 1 / 30)
        return 1e3 * (time.perf_counter() - t0) / frames


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=60, help="frames per per-frame measurement (60)")
    ap.add_argument("--clip-s", type=float, default=10.0, help="clip length [s of simulated time] (10)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "run"
        write_run(run(BenchExcitation(1.25, 25.0), duration_s=args.clip_s), run_dir)
        trace = RunTrace.load(run_dir)
        print(f"GL backend {gl_backend()}, {W}x{H}, {args.frames} frames each")
        base = baseline_ms(trace, args.frames)
        print(f"  baseline: bare mujoco.Renderer, default visuals, overview  {base:6.1f} ms/frame")
        for camera in ("overview", "closeup", "both"):
            ms = frame_ms(trace, camera, args.frames)
            print(f"  RunRenderer.frame camera={camera:<8} (views + overlay)    {ms:6.1f} ms/frame "
                  f"({base / ms:.2f}x the baseline's speed; target <= 50 ms: {'ok' if ms <= 50 else 'MISSED'})")
        info = render_run_video(run_dir, Path(tmp) / "clip.mp4", width=W, height=H, fps=30.0, end=args.clip_s)
        print(f"  {args.clip_s:g}-s clip at 30 fps, camera=both, mp4: {info.n_frames} frames in {info.wall_s:.1f} s "
              f"({1e3 * info.wall_s / info.n_frames:.1f} ms/frame incl. model load, GL context and libx264; "
              f"target < 60 s: {'ok' if info.wall_s < 60 else 'MISSED'})")


if __name__ == "__main__":
    main()
