<!-- 3-link planar arm of Duleba & Opalka, eq 18: l = 1, 2, 3 [m], hinges about z, task (x, y). -->
<mujoco model="planar3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002"/>

  <default>
    <default class="planar3">
      <joint type="hinge" axis="0 0 1" damping="5" armature="0.1"/>
      <geom type="capsule" size="0.08" contype="0" conaffinity="0" density="300" rgba="0.85 0.55 0.2 1"/>
      <site size="0.06" rgba="0.1 0.9 0.1 1" group="1"/>
      <default class="base">
        <geom type="cylinder" size="0.2 0.08" rgba="0.3 0.3 0.35 1"/>
      </default>
      <default class="joint_marker">
        <geom type="cylinder" size="0.12 0.1" rgba="0.25 0.25 0.3 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="planar3">
      <geom name="base" class="base" pos="0 0 -0.08"/>
      <body name="link1">
        <joint name="joint1"/>
        <geom class="joint_marker"/>
        <geom name="link1" fromto="0 0 0 1 0 0"/>
        <body name="link2" pos="1 0 0">
          <joint name="joint2"/>
          <geom class="joint_marker"/>
          <geom name="link2" fromto="0 0 0 2 0 0"/>
          <body name="link3" pos="2 0 0">
            <joint name="joint3"/>
            <geom class="joint_marker"/>
            <geom name="link3" fromto="0 0 0 3 0 0"/>
            <site name="end_effector" pos="3 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <key name="home" qpos="0.3 0.6 0.9"/>
  </keyframe>
</mujoco>
