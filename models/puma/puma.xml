<!-- PUMA 560, first five joints, positional kinematics of eq 20 (Lee, 1982).
     Standard DH chain, body i+1 placed at (a_i, 0, d_i) and rotated by Rx(alpha_i):
     alpha = (-90, 0, 90, -90, 90) deg, a2 = 0.432, d2 = 0.0745, d4 = 0.432 [m],
     tool offset d6 = 0.056 [m] along the last z axis. The origin is the shoulder. -->
<mujoco model="puma">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002"/>

  <default>
    <default class="puma">
      <joint type="hinge" axis="0 0 1" damping="2" armature="0.05"/>
      <geom type="capsule" size="0.04" contype="0" conaffinity="0" density="1000" rgba="0.85 0.85 0.88 1"/>
      <site size="0.015" rgba="0.1 0.9 0.1 1" group="1"/>
      <default class="motor">
        <geom type="cylinder" size="0.06 0.07" rgba="0.25 0.3 0.45 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <geom name="pedestal" type="cylinder" size="0.1 0.33" pos="0 0 -0.33" rgba="0.3 0.3 0.35 1" contype="0" conaffinity="0"/>
    <body name="link1" childclass="puma">
      <joint name="joint1" range="-160 160"/>
      <geom name="trunk" class="motor"/>
      <body name="link2" axisangle="1 0 0 -90">
        <joint name="joint2" range="-225 45"/>
        <geom name="shoulder" class="motor" fromto="0 0 -0.05 0 0 0.12"/>
        <geom name="upper_arm" fromto="0 0 0.0745 0.432 0 0.0745"/>
        <body name="link3" pos="0.432 0 0.0745">
          <joint name="joint3" range="-45 225"/>
          <geom name="elbow" class="motor" size="0.05 0.05"/>
          <body name="link4" axisangle="1 0 0 90">
            <joint name="joint4" range="-100 100"/>
            <geom name="forearm" fromto="0 0 0 0 0 0.432" size="0.035"/>
            <body name="link5" pos="0 0 0.432" axisangle="1 0 0 -90">
              <joint name="joint5" range="-266 266"/>
              <geom name="wrist" type="sphere" size="0.035" rgba="0.25 0.3 0.45 1"/>
              <!-- frame 5 = Rx(90) of this body: its z axis is this body's -y axis -->
              <geom name="tool" fromto="0 0 0 0 -0.056 0" size="0.015" rgba="0.2 0.2 0.25 1"/>
              <site name="end_effector" pos="0 -0.056 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <!-- Task 3 of section 3.2: (-45, -15, 25, 50, -10) deg; qpos is always in radians -->
    <key name="home" qpos="-0.785398163397 -0.261799387799 0.436332312999 0.872664625997 -0.174532925199"/>
  </keyframe>
</mujoco>
