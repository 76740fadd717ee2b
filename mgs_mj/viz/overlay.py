"""The panel under a video frame's views: readouts (time, load voltage and power, energy,
jumps, rotor speed, spring wind), the rectifier's state, gauges of the spring wind and
the rotor speed (30 fps cannot show a ~1-kHz rotor), and graphs of the voltage and energy."""

from __future__ import annotations

from typing import Any

import numpy as np

from mgs_mj.physics import layout
from mgs_mj.viz.trace import RunTrace

VOLTAGE_WINDOW_S = 2.0
"""Span of the scrolling load-voltage graph [s of simulated time], divided by the slow-motion factor."""


_BG, _FG, _DIM = (18, 20, 24), (225, 228, 232), (120, 126, 134)


_C_VOLT, _C_ENERGY, _C_SLOW = (255, 170, 60), (90, 200, 120), (255, 95, 95)


_C_PLUS, _C_MINUS, _C_FREE = (90, 200, 120), (90, 150, 255), (80, 84, 92)


def _si(value: float, unit: str) -> str:
    """``value`` with an SI prefix (m, u, n) and ``unit``, 3 significant digits."""
    for scale, prefix in ((1.0, ""), (1e-3, "m"), (1e-6, "u"), (1e-9, "n")):
        if abs(value) >= scale:
            return f"{value / scale:.3g} {prefix}{unit}"
    return f"0 {unit}"


class Overlay:
    """The panel under the views: readouts, rectifier state, spring gauge and two graphs."""

    def __init__(self, run: RunTrace, width: int, height: int, span: tuple[float, float]):
        from PIL import Image, ImageDraw, ImageFont

        self.run = run
        self.fs = max(9, min((height - 4) // 8 - 3, width // 45))
        self.font = ImageFont.load_default(size=self.fs)
        pad, top = max(4, width // 100), self.fs + 6
        self.text_w = int(0.36 * width)
        gw = (width - self.text_w - 3 * pad) // 2
        self.boxes = [(self.text_w + pad, top, gw, height - top - pad),
                      (self.text_w + 2 * pad + gw, top, gw, height - top - pad)]
        self.vmax = max(float(np.max(np.abs(run.v_load))) if run.v_load.size else 0.0, 1e-6)
        self.e_t = np.linspace(span[0], span[1], self.boxes[1][2])  # time of each energy-graph column [s]
        self.e_cols = np.interp(self.e_t, run.col("t_s"), run.col("load_energy_J"))
        self.e_max = max(float(self.e_cols.max()), 1e-12)
        self.wind_max = max(float(np.max(np.abs(run.wind()))), 1e-9)
        self.speed_max = max(float(np.max(np.abs(run.col("alphad_rad_s")))), 1.0)
        img = Image.new("RGB", (width, height), _BG)
        draw = ImageDraw.Draw(img)
        for x, y, w, h in self.boxes:
            draw.rectangle([x - 1, y - 1, x + w, y + h], outline=_DIM)
        e_top = _si(self.e_max, "J")
        draw.text((self.boxes[1][0], 2), self._fit((f"energy 0..{e_top}", e_top), self.boxes[1][2]),
                  font=self.font, fill=_DIM)
        self.base = np.asarray(img).copy()
        self.base[self.boxes[0][1] + self.boxes[0][3] // 2, self.boxes[0][0]:self.boxes[0][0] + gw] = _DIM

    def draw(self, t: float, dt: float, state: dict[str, np.ndarray], slowmo: float) -> np.ndarray:
        from PIL import Image, ImageDraw

        panel = self.base.copy()
        window = VOLTAGE_WINDOW_S / slowmo
        self._voltage_graph(panel, t, window)
        x, y, _, h = self.boxes[1]
        n = int(np.searchsorted(self.e_t, t, side="right"))
        _fill_columns(panel[y:y + h, x:x + n], h * (1 - self.e_cols[:n] / self.e_max), h, _C_ENERGY)
        img = Image.fromarray(panel)
        d = ImageDraw.Draw(img)
        title = (f"voltage +/-{self.vmax:.2g} V, last {window:.2g} s", f"+/-{self.vmax:.2g} V, {window:.2g} s")
        d.text((self.boxes[0][0], 2), self._fit(title, self.boxes[0][2]), font=self.font, fill=_DIM)
        run, lh, x0 = self.run, self.fs + 3, max(4, panel.shape[1] // 100)
        jumps = int(np.sum(run.jumps[:, layout.J_T0] <= t))
        lines = [(f"t = {t:.3f} s", _FG),
                 (f"load {run.voltage(t):+.3f} V", _C_VOLT),
                 (f"power {_si(run.mean_power(t - dt, t), 'W')}", _C_VOLT),
                 (f"energy {_si(float(state['load_energy_J']), 'J')}, jumps {jumps}", _C_ENERGY),
                 (f"rotor {float(state['alphad_rad_s']):.0f} rad/s", _FG),
                 (f"spring wind {np.degrees(float(state['wind_rad'])):.0f} deg", _FG)]
        for i, (text, color) in enumerate(lines):
            d.text((x0, 2 + i * lh), text, font=self.font, fill=color)
        if slowmo > 1:
            d.text((x0 + self.font.getlength(lines[0][0]) + self.fs, 2), f"slow x{slowmo:g}", font=self.font,
                   fill=_C_SLOW)
        self._gauges(d, x0, 2 + len(lines) * lh, lh, state)
        return np.asarray(img)

    def _fit(self, options: tuple[str, ...], width: int) -> str:
        """The first of ``options`` that fits ``width`` [px] in the panel font (else the last)."""
        return next((o for o in options if self.font.getlength(o) <= width), options[-1])

    def _voltage_graph(self, panel: np.ndarray, t: float, window: float) -> None:
        """Min-max envelope of the load voltage per pixel column over the last ``window`` [s]."""
        x, y, w, h = self.boxes[0]
        edges = np.searchsorted(self.run.t_v, t - window * (1 - np.arange(w + 1) / w))
        seg = self.run.v_load[edges[0]:edges[-1]]
        full = edges[1:] > edges[:-1]
        if not seg.size:
            return
        idx = np.minimum(edges[:-1] - edges[0], seg.size - 1)
        rows = (h - 1) * (0.5 - np.stack([np.maximum.reduceat(seg, idx), np.minimum.reduceat(seg, idx)])
                          / (2 * self.vmax))
        rr = np.arange(h)[:, None]
        mask = (rr >= np.floor(rows[0])) & (rr <= np.ceil(rows[1])) & full[None, :]
        panel[y:y + h, x:x + w][mask] = _C_VOLT

    def _gauges(self, d: Any, x0: int, y0: int, lh: int, state: dict[str, np.ndarray]) -> None:
        """Rectifier state (- ratchet / free / + ratchet), bars of the spring wind and the rotor speed."""
        edge, bw = int(state["edge"]), (self.text_w - x0) // 3 - 4
        for i, (label, e, color) in enumerate(((("- ratchet", "-"), -1, _C_MINUS), (("free", ""), 0, _C_FREE),
                                                (("+ ratchet", "+"), 1, _C_PLUS))):
            bx, label = x0 + i * (bw + 4), self._fit(label, bw - 4)
            d.rectangle([bx, y0, bx + bw, y0 + lh - 2], fill=color if e == edge else _BG, outline=color)
            d.text((bx + 3, y0), label, font=self.font, fill=_BG if e == edge else _DIM)
        y1, full_w = y0 + lh + 2, self.text_w - x0 - 4
        bars = ((abs(float(state["wind_rad"])) / self.wind_max, _C_MINUS),
                (abs(float(state["alphad_rad_s"])) / self.speed_max, _C_VOLT))
        half = (full_w - 4) // 2
        for i, (frac, color) in enumerate(bars):  # spring wind | rotor speed, each 0..its run maximum
            bx = x0 + i * (half + 4)
            d.rectangle([bx, y1, bx + half, y1 + lh // 2], outline=_DIM)
            d.rectangle([bx, y1, bx + int(min(1.0, frac) * half), y1 + lh // 2], fill=color)

def _fill_columns(region: np.ndarray, top: np.ndarray, h: int, color: tuple[int, int, int]) -> None:
    """Fill each column of ``region`` from row ``top`` down to the bottom."""
    if top.size:
        region[np.arange(h)[:, None] >= top[None, :]] = color
