<!-- KUKA youBot arm (5 joints) from its published standard DH table: a (0.033, 0.155, 0.135, 0,
     0) m, d (0.147, 0, 0, 0, 0.2175) m, alpha (pi/2, 0, 0, -pi/2, 0), theta = q1, q2 + pi/2, q3,
     q4 - pi/2, q5 (q = 0 is the arm pointing straight up, the "candle" pose); joint limits from
     the youBot datasheet, relative to that pose: +-169, -65/+90, -151/+146, +-102.5, +-167.5 deg.
     World = the arm's base frame {0}; site "tool" = DH frame {5}. Body link<i> is frame {i-1}:
     joint i turns about its z axis and link<i+1> sits at Rz(offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
     Kinematics model: geoms are markers, masses from their volume. Sources: docs/arms.md. -->
<mujoco model="youbot">
  <compiler angle="degree" autolimits="true"/>
  <option gravity="0 0 0"/>
  <default>
    <joint type="hinge" axis="0 0 1" damping="1"/>
    <geom contype="0" conaffinity="0" density="1000"/>
    <default class="link"><geom type="capsule" rgba="0.6 0.65 0.7 1"/></default>
    <default class="motor"><geom type="cylinder" size="0.0375 0.03" rgba="0.25 0.3 0.35 1"/></default>
  </default>
  <worldbody>
    <body name="link1">
      <joint name="joint1" range="-169 169"/>
      <geom class="motor"/>
      <geom class="link" size="0.03" fromto="0 0 0 0 0 0.147"/>
      <geom class="link" size="0.03" fromto="0 0 0.147 0.033 0 0.147"/>
      <body name="link2" pos="0.033 0 0.147" quat="0.7071067811865476 0.7071067811865475 0 0">
        <joint name="joint2" range="-65 90"/>
        <geom class="motor"/>
        <geom class="link" size="0.03" fromto="0 0 0 0 0.155 0"/>
        <body name="link3" pos="0 0.155 0" quat="0.7071067811865476 0 0 0.7071067811865475">
          <joint name="joint3" range="-151 146"/>
          <geom class="motor"/>
          <geom class="link" size="0.03" fromto="0 0 0 0.135 0 0"/>
          <body name="link4" pos="0.135 0 0">
            <joint name="joint4" range="-102.5 102.5"/>
            <geom class="motor"/>
            <body name="link5" quat="0.5 -0.5 0.5 -0.5">
              <joint name="joint5" range="-167.5 167.5"/>
              <geom class="motor"/>
              <geom class="link" size="0.03" fromto="0 0 0 0 0 0.2175"/>
              <site name="tool" pos="0 0 0.2175" size="0.012"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 0.6 -1.2 -0.6 0"/>
  </keyframe>
</mujoco>
