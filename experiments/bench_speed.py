"""Speed benchmark; same as ``mgs-mj bench-speed``. Prints measured ratios."""

from mgs_mj.sim.benchmark import bench_speed

if __name__ == "__main__":
    bench_speed()
