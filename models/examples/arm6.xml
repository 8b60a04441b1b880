<!-- A 6-joint arm modelled on the Universal Robots UR5's published standard DH parameters
     (d1 0.089159, a2 -0.425, a3 -0.39225, d4 0.10915, d5 0.09465, d6 0.0823 m; alpha1 = alpha4 = pi/2,
     alpha5 = -pi/2), joints +-2 pi. Joint i turns about the z axis of body link<i>; link<i+1> sits at
     Tz(d_i) Tx(a_i) Rx(alpha_i) in it. Kinematics only: the geoms are markers. -->
<mujoco model="arm6">
  <compiler angle="radian"/>
  <option gravity="0 0 0"/>
  <default><geom type="capsule" size="0.03" density="1000" rgba="0.6 0.65 0.7 1"/></default>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" type="hinge" axis="0 0 1" limited="true" range="-6.283185307 6.283185307"/>
      <geom fromto="0 0 0 0 0 0.089159" />
      <body name="link2" pos="0 0 0.089159" quat="0.707106781187 0.707106781187 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1" limited="true" range="-6.283185307 6.283185307"/>
        <geom fromto="0 0 0 -0.425 0 0" />
        <body name="link3" pos="-0.425 0 0" quat="1 0 0 0">
          <joint name="joint3" type="hinge" axis="0 0 1" limited="true" range="-6.283185307 6.283185307"/>
          <geom fromto="0 0 0 -0.39225 0 0" />
          <body name="link4" pos="-0.39225 0 0" quat="1 0 0 0">
            <joint name="joint4" type="hinge" axis="0 0 1" limited="true" range="-6.283185307 6.283185307"/>
            <geom fromto="0 0 0 0 0 0.10915" />
            <body name="link5" pos="0 0 0.10915" quat="0.707106781187 0.707106781187 0 0">
              <joint name="joint5" type="hinge" axis="0 0 1" limited="true" range="-6.283185307 6.283185307"/>
              <geom fromto="0 0 0 0 0 0.09465" />
              <body name="link6" pos="0 0 0.09465" quat="0.707106781187 -0.707106781187 0 0">
                <joint name="joint6" type="hinge" axis="0 0 1" limited="true" range="-6.283185307 6.283185307"/>
                <geom fromto="0 0 0 0 0 0.0823" />
                <site name="tool" pos="0 0 0.0823" size="0.01"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 -1.5708 1.5708 -1.5708 -1.5708 0"/>
  </keyframe>
</mujoco>
