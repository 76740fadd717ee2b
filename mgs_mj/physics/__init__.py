"""The MGS mechanism as plain numerical laws with explicit state (no MuJoCo here).

Modules, in the order energy flows (paper Section II B):
    layout       named slots of the parameter vector P and the state vector S
    spring       spiral spring, eq. (9)
    generator    rotor, detent, EMF, electromagnetic torque and load, eqs. (7)-(12), (14)
    rectifier    two-ratchet rectifier with backlash deadband and anti-return click
    jumps        spring-jump detector (start, end, energy, extended jumps)
    step         one rigid-body step of the whole chain: rectifier -> spring -> rotor
    bound        the generalized rotational harvester bound, eqs. (3)-(4)

Every function is numba-compiled (``njit``) but stays ordinary Python: with
``NUMBA_DISABLE_JIT=1`` it runs as such, and tests call it directly.
"""
