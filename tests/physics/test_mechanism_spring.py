import math

from mgs_mj.physics.spring import spring_energy, spring_torque


def test_spring_torque_is_the_gradient_of_its_energy_eq_9():
    k, eta2, beta, alpha = 9.851e-6, 0.2, 5.0, 3.0
    h = 1e-6
    d_beta = (spring_energy(beta + h, alpha, k, eta2) - spring_energy(beta - h, alpha, k, eta2)) / (2 * h)
    d_alpha = (spring_energy(beta, alpha + h, k, eta2) - spring_energy(beta, alpha - h, k, eta2)) / (2 * h)
    tau = spring_torque(beta, alpha, k, eta2)
    assert math.isclose(d_beta, tau, rel_tol=1e-7)
    assert math.isclose(-d_alpha, eta2 * tau, rel_tol=1e-7)  # the rotor feels T_k = eta2 tau_s
