<!-- quadruped8: a body of our own for the tests (not from any package): a box torso on a
     free joint, four legs of two hinges each (hip about z, knee about the leg's normal),
     eight torque motors. What a researcher brings: an MJCF file with motors, nothing else. -->
<mujoco model="quadruped8">
  <compiler angle="degree"/>
  <option timestep="0.005"/>
  <default>
    <geom friction="1 0.005 0.0001" density="500" rgba="0.7 0.55 0.35 1"/>
    <joint damping="0.5" armature="0.01"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="40 40 0.1" rgba="0.8 0.85 0.8 1"/>
    <body name="torso" pos="0 0 0.35">
      <freejoint name="root"/>
      <geom name="torso" type="box" size="0.3 0.15 0.05"/>
      <body name="leg1_thigh" pos="0.25 0.15 0">
        <joint name="leg1_hip" type="hinge" axis="0 0 1" range="-35 35"/>
        <geom type="capsule" fromto="0 0 0 0.150 0.180 0" size="0.04"/>
        <body name="leg1_shin" pos="0.150 0.180 0">
          <joint name="leg1_knee" type="hinge" axis="-0.15 0.25 0" range="-40 40"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.22" size="0.035"/>
        </body>
      </body>
      <body name="leg2_thigh" pos="0.25 -0.15 0">
        <joint name="leg2_hip" type="hinge" axis="0 0 1" range="-35 35"/>
        <geom type="capsule" fromto="0 0 0 0.150 -0.180 0" size="0.04"/>
        <body name="leg2_shin" pos="0.150 -0.180 0">
          <joint name="leg2_knee" type="hinge" axis="0.15 0.25 0" range="-40 40"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.22" size="0.035"/>
        </body>
      </body>
      <body name="leg3_thigh" pos="-0.25 0.15 0">
        <joint name="leg3_hip" type="hinge" axis="0 0 1" range="-35 35"/>
        <geom type="capsule" fromto="0 0 0 -0.150 0.180 0" size="0.04"/>
        <body name="leg3_shin" pos="-0.150 0.180 0">
          <joint name="leg3_knee" type="hinge" axis="-0.15 -0.25 0" range="-40 40"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.22" size="0.035"/>
        </body>
      </body>
      <body name="leg4_thigh" pos="-0.25 -0.15 0">
        <joint name="leg4_hip" type="hinge" axis="0 0 1" range="-35 35"/>
        <geom type="capsule" fromto="0 0 0 -0.150 -0.180 0" size="0.04"/>
        <body name="leg4_shin" pos="-0.150 -0.180 0">
          <joint name="leg4_knee" type="hinge" axis="0.15 -0.25 0" range="-40 40"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.22" size="0.035"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="leg1_hip" joint="leg1_hip" gear="20" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="leg1_knee" joint="leg1_knee" gear="20" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="leg2_hip" joint="leg2_hip" gear="20" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="leg2_knee" joint="leg2_knee" gear="20" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="leg3_hip" joint="leg3_hip" gear="20" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="leg3_knee" joint="leg3_knee" gear="20" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="leg4_hip" joint="leg4_hip" gear="20" ctrlrange="-1 1" ctrllimited="true"/>
    <motor name="leg4_knee" joint="leg4_knee" gear="20" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
</mujoco>
