"""Off-screen video of a finished run (mgs_mj.viz.render): frames, motion, mp4/GIF output, clean exit."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import imageio.v2 as iio
import mujoco
import numpy as np
import pytest

from mgs_mj.io.runs import write_run
from mgs_mj.motion.excitation import BenchExcitation, ImuTable
from mgs_mj.physics import layout
from mgs_mj.sim.model import load_model
from mgs_mj.sim.simulate import run
from mgs_mj.viz.render import RenderUnavailable, RunRenderer, frame_times, render_run_video, slowmo_windows
from mgs_mj.viz.trace import RunTrace

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bench_dir(tmp_path_factory) -> Path:
    """A short real bench run: 3 s at 1.25 Hz, 25 deg (two spring jumps)."""
    return write_run(run(BenchExcitation(1.25, 25.0), duration_s=3.0), tmp_path_factory.mktemp("render") / "bench")


@pytest.fixture(scope="module")
def bench(bench_dir) -> RunTrace:
    return RunTrace.load(bench_dir)


def _headless_env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("MUJOCO_GL", None)
    env.pop("PYOPENGL_PLATFORM", None)
    return env


def _same_drive_pair(trace: RunTrace, t_max: float) -> tuple[float, float, float]:
    """Two times before t_max with the same drive angle (< 0.1 deg apart) and the widest weight-angle gap."""
    tt = trace.col("t_s")
    keep = tt < t_max
    drive, phi, tt = trace.col("drive_rad")[keep], trace.col("phi_rad")[keep], tt[keep]
    gap = np.where(np.abs(drive[:, None] - drive[None, :]) < np.radians(0.1), np.abs(phi[:, None] - phi[None, :]), 0)
    i, j = np.unravel_index(np.argmax(gap), gap.shape)
    return float(tt[i]), float(tt[j]), float(gap[i, j])


def _project(m, d, cam: int, p: np.ndarray, width: int, height: int) -> tuple[np.ndarray, float]:
    """Pixel (x, y) of world point p in camera ``cam`` and the scale there [px/m] (pinhole, fovy)."""
    x, y, z = d.cam_xmat[cam].reshape(3, 3).T @ (p - d.cam_xpos[cam])
    f = 0.5 * height / np.tan(np.radians(m.cam_fovy[cam]) / 2)
    return np.array([width / 2 + f * x / -z, height / 2 - f * y / -z]), f / -z


def test_frames_are_not_blank(bench):
    with RunRenderer(bench, 640, 480, "both") as r:
        frame = r.frame(0.5, 1 / 30)
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    views, panel = frame[:r.view_height], frame[r.view_height:]
    for view in (views[:, :320], views[:, 320:]):
        assert view.std() > 10, "a camera view is (nearly) uniform"
    assert panel.std() > 5, "the overlay panel is empty"


def test_weight_moves_in_closeup_where_physics_puts_it(bench):
    """Two close-up frames with the arm at the same angle and phi > 20 deg apart differ only at the
    housing, mostly where the weight's sector sits in either frame (projected from the model)."""
    t1, t2, gap = _same_drive_pair(bench, bench.jumps[0, layout.J_T0] - 0.05)
    assert np.degrees(gap) > 20
    with RunRenderer(bench, 640, 480, "closeup") as r:
        f1, f2 = (r.frame(t, 1 / 30)[:r.view_height].astype(int) for t in (t1, t2))
        h, w = r.view_height, r.width
    diff = np.abs(f1 - f2).sum(axis=2)
    assert diff.sum() > 0
    m = load_model("benchtop", bench.params, 5e-4)
    d = mujoco.MjData(m)
    cam = m.camera("closeup").id
    yy, xx = np.mgrid[:h, :w]
    near = np.zeros((h, w), dtype=bool)
    for t in (t1, t2):
        s = bench.at(t)
        for joint, key in (("arm_pivot", "drive_rad"), ("weight_hinge", "phi_rad")):
            d.qpos[m.joint(joint).qposadr[0]] = s[key]
        mujoco.mj_forward(m, d)
        centre, scale = _project(m, d, cam, d.xpos[m.body("housing").id], w, h)
        # the weight is a half disc of radius R about its axis, opening towards its CoM
        hub, _ = _project(m, d, cam, d.xpos[m.body("weight").id], w, h)
        com, _ = _project(m, d, cam, d.xipos[m.body("weight").id], w, h)
        radius = 3 * np.pi * 0.0066 / 4  # the half disc whose centroid is Table I's L = 6.6 mm [m]
        dx, dy = xx - hub[0], yy - hub[1]
        ahead = dx * (com[0] - hub[0]) + dy * (com[1] - hub[1])  # > 0 on the CoM's side of the hub
        near |= (dx**2 + dy**2 <= (1.1 * radius * scale) ** 2) & (ahead >= -0.1 * radius * scale
                                                                 * np.hypot(*np.subtract(com, hub)))
    housing = (xx - centre[0]) ** 2 + (yy - centre[1]) ** 2 <= (m.geom("case").size[0] * scale) ** 2
    assert diff[housing].sum() > 0.98 * diff.sum(), "the image changed outside the housing"
    assert diff[near].sum() > 0.6 * diff.sum(), "the change is not where the weight moved"
    assert near.sum() < 0.8 * housing.sum()


def test_closeup_shows_spring_barrel_and_rotor_angles(bench):
    """Turning beta and alpha by 90 deg (all else equal) changes the close-up at the barrel and the rotor."""
    turned = bench.trace.copy()
    for name in ("beta_rad", "alpha_rad"):
        turned[:, bench.columns.index(name)] += np.pi / 2
    t = 0.5
    views = []
    for trace in (bench, dataclasses.replace(bench, trace=turned)):
        with RunRenderer(trace, 640, 480, "closeup") as r:
            views.append(r.frame(t, 1 / 30)[:r.view_height].astype(int))
    diff = np.abs(views[0] - views[1]).sum(axis=2)
    h, w = diff.shape
    m = load_model("benchtop", bench.params, 5e-4)
    d = mujoco.MjData(m)
    for joint, key in (("arm_pivot", "drive_rad"), ("weight_hinge", "phi_rad")):
        d.qpos[m.joint(joint).qposadr[0]] = bench.at(t)[key]
    mujoco.mj_forward(m, d)
    yy, xx = np.mgrid[:h, :w]
    disks = []
    for body, geom in (("barrel", "barrel_drum"), ("rotor", "rotor_magnet")):
        c, scale = _project(m, d, m.camera("closeup").id, d.xpos[m.body(body).id], w, h)
        disks.append((xx - c[0]) ** 2 + (yy - c[1]) ** 2 <= (1.2 * m.geom(geom).size[0] * scale) ** 2)
    for disk in disks:
        assert diff[disk].sum() > 0.1 * diff.sum(), "a display joint's turn does not show"
    assert diff[disks[0] | disks[1]].sum() > 0.95 * diff.sum()


def test_mp4_decodes_with_expected_frames_and_size(bench_dir, tmp_path):
    info = render_run_video(bench_dir, tmp_path / "clip.mp4", width=320, height=240, fps=20, end=1.0,
                            camera="closeup")
    assert info.n_frames == 20
    with iio.get_reader(info.path) as reader:
        frames = list(reader.iter_data())  # list(reader) asks len(), inf for ffmpeg
        assert reader.get_meta_data()["size"] == (320, 240)
    assert len(frames) == 20 and frames[0].shape == (240, 320, 3)
    assert np.std(frames[10]) > 10


def test_slow_motion_stretches_the_jump(bench, bench_dir, tmp_path):
    """Around a jump frames are 1/(fps*slowmo) apart: the clip gains (slowmo - 1) * fps * span frames."""
    fps, k, lo, hi = 20.0, 4.0, 1.0, 2.0
    (w0, w1), = slowmo_windows(bench.jumps)[:1]
    assert lo < w0 < w1 < hi
    expected = (hi - lo - (w1 - w0)) * fps + (w1 - w0) * fps * k
    times, slow = frame_times(lo, hi, fps, bench.jumps, k)
    assert abs(times.size - expected) <= 2
    steps = np.diff(times)
    np.testing.assert_allclose(steps[slow[:-1]], 1 / (fps * k), rtol=1e-9)
    np.testing.assert_allclose(steps[~slow[:-1]], 1 / fps, rtol=1e-9)
    info = render_run_video(bench_dir, tmp_path / "slow.mp4", width=160, height=120, fps=fps, start=lo, end=hi,
                            slowmo=k, camera="overview")
    with iio.get_reader(info.path) as reader:
        assert sum(1 for _ in reader) == info.n_frames == times.size


def test_gif_output(bench_dir, tmp_path):
    info = render_run_video(bench_dir, tmp_path / "clip.gif", width=160, height=120, fps=10, end=0.5)
    with iio.get_reader(info.path) as reader:
        frames = list(reader.iter_data())
    assert len(frames) == info.n_frames == 5
    assert frames[0].shape[:2] == (120, 160)


@pytest.mark.parametrize("kwargs, match", [
    ({"width": 641}, "width"), ({"height": 10}, "height"), ({"start": 2.0, "end": 1.0}, "time span"),
    ({"end": 99.0}, "time span"), ({"camera": "top"}, "camera"), ({"slowmo": 0.5}, "slow-motion"),
])
def test_bad_options_are_clear_errors(bench_dir, tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        render_run_video(bench_dir, tmp_path / "x.mp4", **kwargs)
    assert not (tmp_path / "x.mp4").exists()


def test_bad_output_suffix(bench_dir, tmp_path):
    with pytest.raises(ValueError, match=r"\.mp4 or \.gif"):
        render_run_video(bench_dir, tmp_path / "x.avi")


def test_disabled_gl_raises_render_unavailable(bench, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "disable")
    with pytest.raises(RenderUnavailable, match="disabled"):
        RunRenderer(bench, 160, 120)


def test_wrist_scene_turns_with_base_yaw(tmp_path):
    """An IMU run renders the housing on its base; frames at yaw angles > 20 deg apart differ."""
    t = np.arange(0.0, 1.2, 0.01)
    gyro = np.column_stack([0 * t, 0 * t, 4.0 * np.cos(2 * np.pi * t)])
    acc = np.column_stack([0 * t, 9.81 + 0 * t, 0 * t])
    trace = RunTrace.load(write_run(run(ImuTable(t, acc, gyro), duration_s=1.0), tmp_path / "imu"))
    assert trace.scene == "wrist"
    yaw = trace.col("drive_rad")
    t1, t2 = float(trace.col("t_s")[np.argmin(yaw)]), float(trace.col("t_s")[np.argmax(yaw)])
    assert np.degrees(yaw.max() - yaw.min()) > 20
    with RunRenderer(trace, 320, 240, "both") as r:
        f1, f2 = (r.frame(tt, 0.05)[:r.view_height].astype(int) for tt in (t1, t2))
    assert f1[:, :160].std() > 10 and f1[:, 160:].std() > 10
    assert np.abs(f1 - f2).mean() > 1


@pytest.mark.parametrize("code", [
    "import sys; from mgs_mj.cli import main; sys.exit(main(['render', RUN, '--out', OUT, '--end', '0.3', "
    "'--width', '160', '--height', '120', '--quiet']))",
    # mujoco imported before any MUJOCO_GL is set: the renderer must still find the headless backend
    "import mujoco; from mgs_mj.viz.render import RunRenderer; from mgs_mj.viz.trace import RunTrace\n"
    "with RunRenderer(RunTrace.load(RUN), 160, 120) as r: assert r.frame(0.5, 0.03).std() > 5",
])
def test_rendering_process_exits_with_empty_stderr(bench_dir, tmp_path, code):
    prog = f"RUN, OUT = {str(bench_dir)!r}, {str(tmp_path / 'v.mp4')!r}\n{code}"
    done = subprocess.run([sys.executable, "-c", prog], cwd=ROOT, env=_headless_env(), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
