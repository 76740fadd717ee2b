"""Labels drawn on the rendered views: the close-up's parts by name, and in the overview a
ring around the housing, which at the tip of a 1-m scene's arm is only a few pixels wide."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

LABEL_BG, LABEL_FG, RING = (18, 20, 24), (240, 240, 240), (255, 210, 80)
ARM_LABEL_M = 0.012
"""The swing-arm label sits this far from the housing towards the pivot [m] (the white bar
the bench close-up sees behind the watch)."""


def project(m: Any, d: Any, cam: int, point: np.ndarray, w: int, h: int) -> tuple[float, float] | None:
    """Pixel (x, y) of world ``point`` [m] in camera ``cam``'s w x h view, or None behind it."""
    rel = np.asarray(d.cam_xmat[cam]).reshape(3, 3).T @ (np.asarray(point) - d.cam_xpos[cam])
    if rel[2] >= -1e-9:  # MuJoCo cameras look along their -z
        return None
    f = 0.5 * h / math.tan(math.radians(float(m.cam_fovy[cam])) / 2)
    return 0.5 * w + f * rel[0] / -rel[2], 0.5 * h - f * rel[1] / -rel[2]


class ViewLabels:
    """Names the parts in the close-up and rings the housing in the overview (in place)."""

    def __init__(self, m: Any, scene: str, font_px: int) -> None:
        from PIL import ImageFont

        self.font = ImageFont.load_default(size=font_px)
        body = {name: int(m.body(name).id) for name in ("housing", "weight", "barrel", "rotor")}
        self.body, self.bench = body, scene == "benchtop"
        self.arm = int(m.body("arm").id) if self.bench else None

    def _points(self, d: Any) -> list[tuple[str, np.ndarray]]:
        b = self.body
        hub, com = d.xpos[b["weight"]], d.xipos[b["weight"]]
        pts = [("oscillating weight", hub + 1.7 * (com - hub)), ("hub (ratchets)", hub),
               ("spring barrel", d.xpos[b["barrel"]]), ("generator rotor", d.xpos[b["rotor"]])]
        if self.bench:
            home, pivot = d.xpos[b["housing"]], d.xpos[self.arm]
            pts.append(("swing arm", home + ARM_LABEL_M * (pivot - home) / np.linalg.norm(pivot - home)))
        return pts

    def draw(self, view: np.ndarray, m: Any, d: Any, cam: int, closeup: bool) -> None:
        """Label ``view`` (h, w, 3 uint8, the render of camera ``cam``)."""
        from PIL import Image, ImageDraw

        h, w = view.shape[:2]
        img = Image.fromarray(view)
        draw = ImageDraw.Draw(img)
        if closeup:
            for text, point in self._points(d):
                xy = project(m, d, cam, point, w, h)
                if xy is not None and 0 <= xy[0] < w and 0 <= xy[1] < h:
                    self._label(draw, xy, text)
        else:
            xy = project(m, d, cam, d.xpos[self.body["housing"]], w, h)
            if xy is not None:
                r = max(6, w // 40)
                draw.ellipse([xy[0] - r, xy[1] - r, xy[0] + r, xy[1] + r], outline=RING, width=2)
                self._label(draw, (xy[0] + r + 2, xy[1] - r), "MGS housing")
        view[:] = np.asarray(img)

    def _label(self, draw: Any, xy: tuple[float, float], text: str) -> None:
        x, y = int(xy[0]) + 3, int(xy[1]) - 3
        box = draw.textbbox((x, y), text, font=self.font)
        draw.rectangle([box[0] - 2, box[1] - 1, box[2] + 2, box[3] + 1], fill=LABEL_BG)
        draw.text((x, y), text, font=self.font, fill=LABEL_FG)
        draw.ellipse([xy[0] - 2, xy[1] - 2, xy[0] + 2, xy[1] + 2], fill=RING)
