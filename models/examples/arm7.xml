<!-- A 7-joint redundant arm modelled on the Franka Emika Panda's published modified (Craig) DH
     parameters (a3 0.0825, a4 -0.0825, a6 0.088, d1 0.333, d3 0.316, d5 0.384, flange d 0.107 m)
     and joint limits. Body link<i> sits at Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i) in its parent and
     joint i turns about its z axis. Kinematics only: the geoms are markers. -->
<mujoco model="arm7">
  <compiler angle="radian"/>
  <option gravity="0 0 0"/>
  <default><geom type="sphere" size="0.04" density="1000" rgba="0.9 0.9 0.92 1"/></default>
  <worldbody>
    <body name="link1" pos="0 -0 0.333" quat="1 0 0 0">
      <joint name="joint1" type="hinge" axis="0 0 1" limited="true" range="-2.8973 2.8973"/>
      <geom/>
      <body name="link2" pos="0 0 0" quat="0.707106781187 -0.707106781187 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1" limited="true" range="-1.7628 1.7628"/>
        <geom/>
        <geom type="capsule" size="0.03" fromto="0 0 0 0 -0.316 1.93494e-17"/>
        <body name="link3" pos="0 -0.316 1.93494e-17" quat="0.707106781187 0.707106781187 0 0">
          <joint name="joint3" type="hinge" axis="0 0 1" limited="true" range="-2.8973 2.8973"/>
          <geom/>
          <geom type="capsule" size="0.03" fromto="0 0 0 0.0825 -0 0"/>
          <body name="link4" pos="0.0825 -0 0" quat="0.707106781187 0.707106781187 0 0">
            <joint name="joint4" type="hinge" axis="0 0 1" limited="true" range="-3.0718 -0.0698"/>
            <geom/>
            <geom type="capsule" size="0.03" fromto="0 0 0 -0.0825 0.384 2.35132e-17"/>
            <body name="link5" pos="-0.0825 0.384 2.35132e-17" quat="0.707106781187 -0.707106781187 0 0">
              <joint name="joint5" type="hinge" axis="0 0 1" limited="true" range="-2.8973 2.8973"/>
              <geom/>
              <body name="link6" pos="0 -0 0" quat="0.707106781187 0.707106781187 0 0">
                <joint name="joint6" type="hinge" axis="0 0 1" limited="true" range="-0.0175 3.7525"/>
                <geom/>
                <geom type="capsule" size="0.03" fromto="0 0 0 0.088 -0 0"/>
                <body name="link7" pos="0.088 -0 0" quat="0.707106781187 0.707106781187 0 0">
                  <joint name="joint7" type="hinge" axis="0 0 1" limited="true" range="-2.8973 2.8973"/>
                  <geom/>
                  <geom type="capsule" size="0.03" fromto="0 0 0 0 0 0.107"/>
                  <site name="flange" pos="0 0 0.107" size="0.01"/>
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
