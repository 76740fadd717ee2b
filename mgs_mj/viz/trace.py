"""A run as the renderer and the report read it back from its directory: the decimated
state trace, the jump log and the load voltage, with interpolation by time."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mgs_mj.physics import layout


@dataclass(frozen=True)
class RunTrace:
    """A finished run as the renderer and the report read it (SI units, time from t = 0).

    Attributes:
        scene: "benchtop" or "wrist".
        trace: trace.npz rows; :meth:`col` gives a column by its name in ``sim.coupling.TRACE_COLUMNS``.
        jumps: spring jumps, columns ``mechanism.layout.J_*``.
        t_v, v_load: load-voltage sample times [s] and voltage [V] from the recording.
    """

    path: Path
    scene: str
    label: str
    params: Any
    load_ohm: float
    trace: np.ndarray
    columns: tuple[str, ...]
    jumps: np.ndarray
    t_v: np.ndarray
    v_load: np.ndarray
    summary: dict[str, Any] | None

    @classmethod
    def load(cls, run_dir: str | Path) -> RunTrace:
        """Read a run directory written by :func:`mgs_mj.io.runs.write_run`."""
        from mgs_mj.io.runs import load_run
        from mgs_mj.params import Params

        path = Path(run_dir)
        rec, summary = load_run(path)
        npz_path = path / "trace.npz"
        if not npz_path.exists():
            raise FileNotFoundError(f"{npz_path} is missing: rendering needs a simulated run (mgs-mj bench/imu)")
        with np.load(npz_path) as z:
            trace, columns, jumps = z["trace"], tuple(str(c) for c in z["columns"]), z["jumps"]
        if summary and summary.get("params"):
            raw = dict(summary["params"])
            params = Params.nominal(raw.pop("damping", "hybrid")).replace(**raw)
        else:
            params = Params.nominal()
        return cls(path=path, scene="benchtop" if rec.excitation == "benchtop" else "wrist", label=rec.label,
                   params=params, load_ohm=rec.load_ohm, trace=trace, columns=columns,
                   jumps=jumps.reshape(-1, layout.J_SIZE), t_v=np.asarray(rec.t_s), v_load=np.asarray(rec.v_load_V),
                   summary=summary)

    def col(self, name: str) -> np.ndarray:
        """A trace column by name ("t_s", "phi_rad", "beta_rad", ...)."""
        return self.trace[:, self.columns.index(name)]

    @property
    def t_end(self) -> float:
        """Time of the last trace row [s]."""
        return float(self.trace[-1, 0])

    def wind(self) -> np.ndarray:
        """Spring wind beta - eta2 alpha at each trace row [rad] (tau_s / k)."""
        return self.col("beta_rad") - self.params.eta2 * self.col("alpha_rad")

    def at(self, t: np.ndarray | float) -> dict[str, np.ndarray]:
        """State at times ``t`` [s]: angles and energy interpolated, the ratchet edge held."""
        tt = self.col("t_s")
        t = np.asarray(t, dtype=float)
        out = {name: np.interp(t, tt, self.col(name))
               for name in ("drive_rad", "phi_rad", "beta_rad", "alpha_rad", "alphad_rad_s", "load_energy_J")}
        out["wind_rad"] = np.interp(t, tt, self.wind())
        out["edge"] = self.col("edge")[np.clip(np.searchsorted(tt, t, side="right") - 1, 0, tt.size - 1)]
        return out

    def voltage(self, t: float) -> float:
        """Load voltage at ``t`` [V] (linear between samples)."""
        return float(np.interp(t, self.t_v, self.v_load))

    def mean_power(self, t0: float, t1: float) -> float:
        """Mean load power v^2 / R_l over [t0, t1] [W] (the nearest sample when the span holds none)."""
        i0, i1 = np.searchsorted(self.t_v, [t0, t1])
        v = self.v_load[i0:i1] if i1 > i0 else np.array([self.voltage(t1)])
        return float(np.mean(v * v) / self.load_ohm)
