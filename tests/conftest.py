"""Shared fixtures: short runs computed once per session."""

import pytest

from mgs_mj.motion.excitation import BenchExcitation
from mgs_mj.sim.simulate import run


@pytest.fixture(scope="session")
def bench_run_40s():
    """The default-accuracy 40-s run at 1.25 Hz / 25 deg / 1200 ohm (hybrid)."""
    return run(BenchExcitation(1.25, 25.0), load_ohm=1200.0, duration_s=40.0)
