<!-- SCARA (R, R, P, R) of Duleba & Opalka, eq 19: d1 = 0.8, a1 = 0.445, a2 = 0.355 [m].
     x = a1 c1 + a2 c12, y = a1 s1 + a2 s12, z = d1 + q3 with q3 in (0, 0.8) [m],
     phi = q1 + q2 + q4 (rotation of the end-effector site about z). -->
<mujoco model="scara">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002"/>

  <default>
    <default class="scara">
      <joint type="hinge" axis="0 0 1" damping="5" armature="0.05"/>
      <geom type="capsule" size="0.04" contype="0" conaffinity="0" density="1000" rgba="0.9 0.9 0.92 1"/>
      <site size="0.02" rgba="0.1 0.9 0.1 1" group="1"/>
      <default class="column">
        <geom type="cylinder" rgba="0.3 0.3 0.35 1"/>
      </default>
      <default class="quill">
        <joint type="slide" axis="0 0 1" range="0 0.8"/>
        <geom type="cylinder" size="0.015" rgba="0.6 0.6 0.65 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="scara">
      <geom name="column" class="column" size="0.09 0.4" pos="0 0 0.4"/>
      <body name="link1" pos="0 0 0.8">
        <joint name="joint1"/>
        <geom name="link1" fromto="0 0 0 0.445 0 0"/>
        <body name="link2" pos="0.445 0 0">
          <joint name="joint2"/>
          <geom name="link2" fromto="0 0 0 0.355 0 0" rgba="0.85 0.3 0.2 1"/>
          <geom name="elbow" class="column" size="0.05 0.03"/>
          <body name="quill" pos="0.355 0 0">
            <joint name="joint3" class="quill"/>
            <geom name="quill" class="quill" fromto="0 0 -0.4 0 0 0.1"/>
            <body name="wrist">
              <joint name="joint4"/>
              <geom name="flange" type="box" size="0.06 0.015 0.01" rgba="0.2 0.2 0.25 1"/>
              <site name="end_effector"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <key name="home" qpos="0.3 0.9 0.4 0"/>
  </keyframe>
</mujoco>
