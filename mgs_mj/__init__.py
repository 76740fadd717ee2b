"""mgs-mj: a MuJoCo physical testbench for the Kinetron microgenerator system."""

import hashlib
import os
from pathlib import Path

__version__ = "0.1.0"


def _numba_cache_dir() -> str:
    """A numba cache directory keyed by the source of every compiled module.

    numba's on-disk cache of a function does not notice edits to the functions it
    calls in other modules (a stale hook would keep running old physics), so the
    cache lives in a directory named by a hash of all of them.
    """
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    compiled = ("physics", "sim", "motion", "control")  # every package with njit code
    for path in sorted(p for pkg in compiled for p in here.glob(f"{pkg}/*.py")):
        digest.update(path.read_bytes())
    root = os.environ.get("MGS_MJ_CACHE", str(Path.home() / ".cache" / "mgs-mj"))
    return str(Path(root) / f"numba-{digest.hexdigest()[:16]}")


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()
    try:
        import numba.core.config as _nb_config

        _nb_config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
    except ImportError:  # pragma: no cover - numba is a dependency
        pass
