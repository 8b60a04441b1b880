<!-- Universal Robots UR5e from its published standard DH table (Universal Robots, "DH parameters
     for calculations of kinematics and dynamics"): d1 0.1625, a2 -0.425, a3 -0.3922, d4 0.1333,
     d5 0.0997, d6 0.0996 m; alpha (pi/2, 0, 0, pi/2, -pi/2, 0). Joint limits +-2 pi on every joint
     (datasheet: +-360 deg). World = the DH base frame {0}; site "tool" = DH frame {6} (the tool
     flange). Body link<i> is frame {i-1}: joint i turns about its z axis and link<i+1> sits at
     Tz(d_i) Tx(a_i) Rx(alpha_i). Kinematics model: geoms are markers, masses from their volume.
     Sources and checks: docs/arms.md. -->
<mujoco model="ur5e">
  <compiler angle="degree" autolimits="true"/>
  <option gravity="0 0 0"/>
  <default>
    <joint type="hinge" axis="0 0 1" damping="1"/>
    <geom contype="0" conaffinity="0" density="1000"/>
    <default class="link"><geom type="capsule" rgba="0.6 0.65 0.7 1"/></default>
    <default class="motor"><geom type="cylinder" size="0.05625 0.045" rgba="0.25 0.3 0.35 1"/></default>
  </default>
  <worldbody>
    <body name="link1">
      <joint name="joint1" range="-360 360"/>
      <geom class="motor"/>
      <geom class="link" size="0.045" fromto="0 0 0 0 0 0.1625"/>
      <body name="link2" pos="0 0 0.1625" quat="0.7071067811865476 0.7071067811865475 0 0">
        <joint name="joint2" range="-360 360"/>
        <geom class="motor"/>
        <geom class="link" size="0.045" fromto="0 0 0 -0.425 0 0"/>
        <body name="link3" pos="-0.425 0 0">
          <joint name="joint3" range="-360 360"/>
          <geom class="motor"/>
          <geom class="link" size="0.045" fromto="0 0 0 -0.3922 0 0"/>
          <body name="link4" pos="-0.3922 0 0">
            <joint name="joint4" range="-360 360"/>
            <geom class="motor"/>
            <geom class="link" size="0.045" fromto="0 0 0 0 0 0.1333"/>
            <body name="link5" pos="0 0 0.1333" quat="0.7071067811865476 0.7071067811865475 0 0">
              <joint name="joint5" range="-360 360"/>
              <geom class="motor"/>
              <geom class="link" size="0.045" fromto="0 0 0 0 0 0.0997"/>
              <body name="link6" pos="0 0 0.0997" quat="0.7071067811865476 -0.7071067811865475 0 0">
                <joint name="joint6" range="-360 360"/>
                <geom class="motor"/>
                <geom class="link" size="0.045" fromto="0 0 0 0 0 0.0996"/>
                <site name="tool" pos="0 0 0.0996" size="0.018"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 -1.570796 1.570796 -1.570796 -1.570796 0"/>
  </keyframe>
</mujoco>
