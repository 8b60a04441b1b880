<!-- Scene for the puma: the robot, a floor, lights and a mocap goal marker. -->
<mujoco model="puma scene">
  <include file="puma.xml"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="30" elevation="-50"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="2 2 0.05" pos="0 0 -0.85" type="plane" material="groundplane" contype="0" conaffinity="0"/>
    <body name="goal" mocap="true">
      <geom name="goal" type="sphere" size="0.03" rgba="0.9 0.1 0.1 0.6" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
