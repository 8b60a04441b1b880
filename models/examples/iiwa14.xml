<!-- KUKA LBR iiwa 14 R820 from its standard DH table: a = 0, d (0.36, 0, 0.42, 0, 0.4, 0, 0.126)
     m, alpha (-pi/2, pi/2, pi/2, -pi/2, -pi/2, pi/2, 0); joint limits from the datasheet: +-170,
     +-120, +-170, +-120, +-170, +-120, +-175 deg. World = the base frame {0}; site "tool" = DH
     frame {7} (the flange, 0.126 m past the wrist). Body link<i> is frame {i-1}: joint i turns
     about its z axis and link<i+1> sits at Tz(d_i) Rx(alpha_i). Kinematics model: geoms are
     markers, masses from their volume. Sources and checks: docs/arms.md. -->
<mujoco model="iiwa14">
  <compiler angle="degree" autolimits="true"/>
  <option gravity="0 0 0"/>
  <default>
    <joint type="hinge" axis="0 0 1" damping="1"/>
    <geom contype="0" conaffinity="0" density="1000"/>
    <default class="link"><geom type="capsule" rgba="0.6 0.65 0.7 1"/></default>
    <default class="motor"><geom type="cylinder" size="0.0625 0.05" rgba="0.25 0.3 0.35 1"/></default>
  </default>
  <worldbody>
    <body name="link1">
      <joint name="joint1" range="-170 170"/>
      <geom class="motor"/>
      <geom class="link" size="0.05" fromto="0 0 0 0 0 0.36"/>
      <body name="link2" pos="0 0 0.36" quat="0.7071067811865476 -0.7071067811865475 0 0">
        <joint name="joint2" range="-120 120"/>
        <geom class="motor"/>
        <body name="link3" quat="0.7071067811865476 0.7071067811865475 0 0">
          <joint name="joint3" range="-170 170"/>
          <geom class="motor"/>
          <geom class="link" size="0.05" fromto="0 0 0 0 0 0.42"/>
          <body name="link4" pos="0 0 0.42" quat="0.7071067811865476 0.7071067811865475 0 0">
            <joint name="joint4" range="-120 120"/>
            <geom class="motor"/>
            <body name="link5" quat="0.7071067811865476 -0.7071067811865475 0 0">
              <joint name="joint5" range="-170 170"/>
              <geom class="motor"/>
              <geom class="link" size="0.05" fromto="0 0 0 0 0 0.4"/>
              <body name="link6" pos="0 0 0.4" quat="0.7071067811865476 -0.7071067811865475 0 0">
                <joint name="joint6" range="-120 120"/>
                <geom class="motor"/>
                <body name="link7" quat="0.7071067811865476 0.7071067811865475 0 0">
                  <joint name="joint7" range="-175 175"/>
                  <geom class="motor"/>
                  <geom class="link" size="0.05" fromto="0 0 0 0 0 0.126"/>
                  <site name="tool" pos="0 0 0.126" size="0.02"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 0.523599 0 -1.570796 0 1.047198 0"/>
  </keyframe>
</mujoco>
