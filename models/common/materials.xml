<!-- Shared visual assets for the mgs-mj scenes (visual only; no physics here). -->
<mujoco>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".22 .24 .27" rgb2=".28 .30 .33" width="256" height="256"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1=".55 .65 .78" rgb2=".12 .14 .18" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance=".05"/>
    <material name="aluminium" rgba=".75 .77 .80 1" specular=".6" shininess=".6"/>
    <material name="steel" rgba=".45 .47 .50 1" specular=".5"/>
    <material name="case" rgba=".20 .22 .26 .35"/>
    <material name="brass" rgba=".85 .65 .25 1" specular=".7" shininess=".7"/>
    <!-- The oscillating weight is a half disc (a sector) of brass/tungsten; drawn translucent so
         the spring barrel and rotor behind it stay visible. -->
    <material name="weight" rgba=".85 .65 .25 .55" specular=".7" shininess=".7"/>
    <material name="magnet" rgba=".75 .15 .15 1"/>
    <material name="magnet_mark" rgba=".95 .95 .95 1"/>
    <material name="spring" rgba=".25 .55 .85 1"/>
    <!-- Half disc of radius 15.5 mm, 2.4 mm thick, centred on the weight's axis and opening
         towards +x: its centroid 4 R / (3 pi) = 6.6 mm out is the eccentricity L of Table I. -->
    <mesh name="weight_sector" vertex="0.00000 -0.01550 -0.0012  0.00000 -0.01550 0.0012  0.00269 -0.01526 -0.0012  0.00269 -0.01526 0.0012  0.00530 -0.01457 -0.0012  0.00530 -0.01457 0.0012  0.00775 -0.01342 -0.0012  0.00775 -0.01342 0.0012  0.00996 -0.01187 -0.0012  0.00996 -0.01187 0.0012  0.01187 -0.00996 -0.0012  0.01187 -0.00996 0.0012  0.01342 -0.00775 -0.0012  0.01342 -0.00775 0.0012  0.01457 -0.00530 -0.0012  0.01457 -0.00530 0.0012  0.01526 -0.00269 -0.0012  0.01526 -0.00269 0.0012  0.01550 0.00000 -0.0012  0.01550 0.00000 0.0012  0.01526 0.00269 -0.0012  0.01526 0.00269 0.0012  0.01457 0.00530 -0.0012  0.01457 0.00530 0.0012  0.01342 0.00775 -0.0012  0.01342 0.00775 0.0012  0.01187 0.00996 -0.0012  0.01187 0.00996 0.0012  0.00996 0.01187 -0.0012  0.00996 0.01187 0.0012  0.00775 0.01342 -0.0012  0.00775 0.01342 0.0012  0.00530 0.01457 -0.0012  0.00530 0.01457 0.0012  0.00269 0.01526 -0.0012  0.00269 0.01526 0.0012  0.00000 0.01550 -0.0012  0.00000 0.01550 0.0012"/>
  </asset>
  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2"/>
    </default>
    <default class="display_joint">
      <!-- Joints whose angle the mechanism hook writes each step for rendering only:
           their bodies are massless in effect and carry no physics. -->
      <joint type="hinge" axis="0 0 1" damping="0" armature="0"/>
    </default>
  </default>
</mujoco>
