"""Controllers in the loop: the dm_control environment and the limited stepper motor.

    env            ``load()`` -> dm_control Environment (HarvestTask, named Physics getters)
    stepper_motor  a stepper with pull-out torque and missed steps
"""
