"""mgs-mj: a MuJoCo physical testbench for the Kinetron microgenerator system."""

__version__ = "0.1.0"
