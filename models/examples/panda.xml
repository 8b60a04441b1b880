<!-- Franka Emika Panda from the modified (Craig) DH table in Franka's documentation: a (0, 0, 0,
     0.0825, -0.0825, 0, 0.088) m, d (0.333, 0, 0.316, 0, 0.384, 0, 0) m, alpha (0, -pi/2, pi/2,
     pi/2, -pi/2, pi/2, pi/2), flange d 0.107 m; joint limits from the datasheet. World = the base
     frame {0}; site "tool" = the flange frame F. Body link<i> sits at Rx(alpha_{i-1}) Tx(a_{i-1})
     Tz(d_i) in its parent and joint i turns about its z axis. Kinematics model: geoms are markers,
     masses from their volume. Sources and checks: docs/arms.md. -->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 0"/>
  <default>
    <joint type="hinge" axis="0 0 1" damping="1"/>
    <geom contype="0" conaffinity="0" density="1000"/>
    <default class="link"><geom type="capsule" rgba="0.6 0.65 0.7 1"/></default>
    <default class="motor"><geom type="cylinder" size="0.05625 0.045" rgba="0.25 0.3 0.35 1"/></default>
  </default>
  <worldbody>
    <body name="link1" pos="0 0 0.333">
      <joint name="joint1" range="-2.8973 2.8973"/>
      <geom class="motor"/>
      <body name="link2" quat="0.7071067811865476 -0.7071067811865475 0 0">
        <joint name="joint2" range="-1.7628 1.7628"/>
        <geom class="motor"/>
        <geom class="link" size="0.045" fromto="0 0 0 0 -0.316 0"/>
        <body name="link3" pos="0 -0.316 0" quat="0.7071067811865476 0.7071067811865475 0 0">
          <joint name="joint3" range="-2.8973 2.8973"/>
          <geom class="motor"/>
          <geom class="link" size="0.045" fromto="0 0 0 0.0825 0 0"/>
          <body name="link4" pos="0.0825 0 0" quat="0.7071067811865476 0.7071067811865475 0 0">
            <joint name="joint4" range="-3.0718 -0.0698"/>
            <geom class="motor"/>
            <geom class="link" size="0.045" fromto="0 0 0 -0.0825 0 0"/>
            <geom class="link" size="0.045" fromto="-0.0825 0 0 -0.0825 0.384 0"/>
            <body name="link5" pos="-0.0825 0.384 0" quat="0.7071067811865476 -0.7071067811865475 0 0">
              <joint name="joint5" range="-2.8973 2.8973"/>
              <geom class="motor"/>
              <body name="link6" quat="0.7071067811865476 0.7071067811865475 0 0">
                <joint name="joint6" range="-0.0175 3.7525"/>
                <geom class="motor"/>
                <geom class="link" size="0.045" fromto="0 0 0 0.088 0 0"/>
                <body name="link7" pos="0.088 0 0" quat="0.7071067811865476 0.7071067811865475 0 0">
                  <joint name="joint7" range="-2.8973 2.8973"/>
                  <geom class="motor"/>
                  <geom class="link" size="0.045" fromto="0 0 0 0 0 0.107"/>
                  <site name="tool" pos="0 0 0.107" size="0.018"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398"/>
  </keyframe>
</mujoco>
