<!-- The watch housing with the Kinetron MGS inside, included by benchtop.xml and wrist.xml.

     Housing frame (docs/model.md): z along the oscillating weight's axis, x and y in
     the plane it turns in. The weight's centre of mass sits at L (cos phi, sin phi),
     phi = joint "weight_hinge" (rad, relative to the housing).

     Values are the nominal Kinetron MGS (paper Table I, nominal-params.json); the
     loader (mgs_mj/sim/model.py) rewrites mass, inertia, eccentricity and bearing damping
     from mgs_mj.Params, so these numbers document the nominal model and a model
     loaded bare from XML is the nominal one. -->
<mujoco>
  <body name="housing" gravcomp="1">
    <!-- Watch case, ~36 mm diameter, 9 mm thick, 20 g (visual and inertia only). -->
    <inertial pos="0 0 0" mass="0.02" diaginertia="1.7e-6 1.7e-6 3.3e-6"/>
    <geom name="case" class="visual" type="cylinder" size="0.018 0.0045" material="case"/>
    <geom name="dial_mark" class="visual" type="box" pos="0 0.0165 0.0046" size="0.0008 0.0015 0.0002" material="aluminium"/>
    <!-- IMU site on the weight's axis: the specific force "at the weight's pivot" of eq. (5). -->
    <site name="imu" pos="0 0 0" size="0.002" rgba="0 1 0 1"/>

    <!-- Oscillating weight (Table I): m = 4.0e-3 kg, I about CoM = 2.6e-7 kg m^2,
         eccentricity L = 6.6e-3 m. Bearing losses of eq. (5): viscous b_m as joint
         damping (hybrid set 1.5e-6 N m s; viscous-only set 3e-5 N m s); Coulomb T_c
         (hybrid 7.5e-5 N m) as frictionloss, which the hook also uses, with a bias
         torque, for the one-way ratchet band (mgs_mj/sim/coupling.py). solreffriction is
         stiff (clamped to 2 dt) and the model uses noslip so the weight sticks
         instead of creeping (notes: frictionloss creep). -->
    <body name="weight" pos="0 0 0.002">
      <joint name="weight_hinge" type="hinge" axis="0 0 1" damping="1.5e-6" frictionloss="7.5e-5"
             solreffriction="0.0001 1" solimpfriction="0.9999 0.9999 0.001"/>
      <inertial pos="0.0066 0 0" mass="0.004" diaginertia="1.3e-7 1.3e-7 2.6e-7"/>
      <geom name="weight_hub" class="visual" type="cylinder" size="0.0025 0.0014" material="steel"/>
      <geom name="weight_sector" class="visual" type="mesh" mesh="weight_sector" material="weight"/>
    </body>

    <!-- Spring barrel: display of the rectifier-side spring end beta (rad). -->
    <body name="barrel" gravcomp="1" pos="-0.008 -0.006 -0.002">
      <joint name="barrel_hinge" class="display_joint"/>
      <inertial pos="0 0 0" mass="1e-5" diaginertia="1e-12 1e-12 1e-12"/>
      <geom name="barrel_drum" class="visual" type="cylinder" size="0.004 0.0008" material="spring"/>
      <!-- angle marks on both faces: the bench close-up sees -z, the wrist close-up +z -->
      <geom name="barrel_mark" class="visual" type="box" pos="0.0025 0 0.0009" size="0.0015 0.0004 0.0001" material="magnet_mark"/>
      <geom name="barrel_mark_back" class="visual" type="box" pos="0.0025 0 -0.0009" size="0.0015 0.0004 0.0001" material="magnet_mark"/>
    </body>

    <!-- Generating rotor (Table I): 14-pole magnet, I_gt = 5.5e-11 kg m^2, p = 7.
         Display of alpha (rad); its dynamics are eq. (12) in mgs_mj/physics/generator.py. -->
    <body name="rotor" gravcomp="1" pos="0.008 -0.008 -0.002">
      <joint name="rotor_hinge" class="display_joint"/>
      <inertial pos="0 0 0" mass="1e-4" diaginertia="2.75e-11 2.75e-11 5.5e-11"/>
      <geom name="rotor_magnet" class="visual" type="cylinder" size="0.0015 0.001" material="magnet"/>
      <geom name="rotor_mark" class="visual" type="box" pos="0.0009 0 0.0011" size="0.0007 0.0002 0.0001" material="magnet_mark"/>
      <geom name="rotor_mark_back" class="visual" type="box" pos="0.0009 0 -0.0011" size="0.0007 0.0002 0.0001" material="magnet_mark"/>
    </body>
  </body>
</mujoco>
