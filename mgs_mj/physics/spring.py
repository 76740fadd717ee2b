"""Spiral spring between the rectifier and the generator gear, eq. (9)."""

from numba import njit


@njit(cache=True)
def spring_torque(beta: float, alpha: float, k: float, eta2: float) -> float:
    """Spring moment tau_s = k (beta - eta2 alpha) [N m].

    The rotor feels eta2 tau_s (eq. (9), T_k); the weight, while a ratchet is
    engaged, tau_s / eta1 (eq. (13): T_k / (eta1 eta2)).
    """
    return k * (beta - eta2 * alpha)


@njit(cache=True)
def spring_energy(beta: float, alpha: float, k: float, eta2: float) -> float:
    """Energy stored in the spring, k (beta - eta2 alpha)^2 / 2 [J]."""
    return 0.5 * k * (beta - eta2 * alpha) ** 2
