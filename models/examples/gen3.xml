<!-- Kinova Gen3 7-DoF (spherical wrist) from the classic DH table of Kinova's Gen3 user guide:
     base row alpha = pi; rows 1-7: a = 0, alpha = pi/2 (row 7: pi), d = -(0.1564 + 0.1284),
     -(0.0054 + 0.0064), -(0.2104 + 0.2104), -(0.0064 + 0.0064), -(0.2084 + 0.1059), 0,
     -(0.1059 + 0.0615) m, theta = q1, q2 + pi, ..., q7 + pi. Joints 1, 3, 5, 7 are continuous
     (unlimited hinges); joints 2, 4, 6 are limited to +-128.9, +-147.8, +-120.3 deg. World = the
     base frame (z up); site "tool" = DH frame {7} (the tool interface). Body link<i> is frame
     {i-1}: joint i turns about its z axis and link<i+1> sits at Rz(offset_i) Tz(d_i) Rx(alpha_i).
     Kinematics model: geoms are markers, masses from their volume. Sources: docs/arms.md. -->
<mujoco model="gen3">
  <compiler angle="degree" autolimits="true"/>
  <option gravity="0 0 0"/>
  <default>
    <joint type="hinge" axis="0 0 1" damping="1"/>
    <geom contype="0" conaffinity="0" density="1000"/>
    <default class="link"><geom type="capsule" rgba="0.6 0.65 0.7 1"/></default>
    <default class="motor"><geom type="cylinder" size="0.05 0.04" rgba="0.25 0.3 0.35 1"/></default>
  </default>
  <worldbody>
    <body name="link1" quat="0 1 0 0">
      <joint name="joint1"/>
      <geom class="motor"/>
      <geom class="link" size="0.04" fromto="0 0 0 0 0 -0.2848"/>
      <body name="link2" pos="0 0 -0.2848" quat="0.7071067811865476 0.7071067811865475 0 0">
        <joint name="joint2" range="-128.9 128.9"/>
        <geom class="motor"/>
        <geom class="link" size="0.04" fromto="0 0 0 0 0 -0.0118"/>
        <body name="link3" pos="0 0 -0.0118" quat="0 0 0.7071067811865475 0.7071067811865476">
          <joint name="joint3"/>
          <geom class="motor"/>
          <geom class="link" size="0.04" fromto="0 0 0 0 0 -0.4208"/>
          <body name="link4" pos="0 0 -0.4208" quat="0 0 0.7071067811865475 0.7071067811865476">
            <joint name="joint4" range="-147.8 147.8"/>
            <geom class="motor"/>
            <geom class="link" size="0.04" fromto="0 0 0 0 0 -0.0128"/>
            <body name="link5" pos="0 0 -0.0128" quat="0 0 0.7071067811865475 0.7071067811865476">
              <joint name="joint5"/>
              <geom class="motor"/>
              <geom class="link" size="0.04" fromto="0 0 0 0 0 -0.3143"/>
              <body name="link6" pos="0 0 -0.3143" quat="0 0 0.7071067811865475 0.7071067811865476">
                <joint name="joint6" range="-120.3 120.3"/>
                <geom class="motor"/>
                <body name="link7" quat="0 0 0.7071067811865475 0.7071067811865476">
                  <joint name="joint7"/>
                  <geom class="motor"/>
                  <geom class="link" size="0.04" fromto="0 0 0 0 0 -0.1674"/>
                  <site name="tool" pos="0 0 -0.1674" quat="0 0 1 0" size="0.016"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 0.261799 3.141593 -2.268928 0 0.959931 1.570796"/>
  </keyframe>
</mujoco>
