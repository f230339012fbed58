<!-- TwoWheeled: Khepera-like differential drive (LpzRobots Nimm2). Reference values:
     body capsule radius 0.25 m, length 0.5 m, mass 4 kg; wheels radius 0.25 m, mass
     0.2 kg, high friction; velocity motors, 12 rad/s at |y| = 1, force limit 5. -->
<mujoco model="twowheeled">
  <compiler angle="radian" autolimits="true"/>
  <!-- 2.5 ms physics step, 4 substeps per 10 ms control period (see spherical.xml) -->
  <option timestep="0.0025" integrator="implicitfast"/>
  <visual><global offwidth="1280" offheight="720"/><quality shadowsize="2048"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".82 .84 .86" rgb2=".68 .70 .72"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="wall" rgba=".55 .45 .35 1"/>
    <material name="obstacle" rgba=".45 .55 .65 1"/>
  </asset>
  <worldbody>
    <light pos="0 0 8" dir="0 0 -1" directional="true"/>
    <!-- contype/conaffinity bits: 1 = floor, 2 = walls and obstacles -->
    <geom name="floor" type="plane" size="0 0 0.1" material="grid" contype="1" conaffinity="1"/>
    <!-- ARENA -->
    <body name="robot" pos="0 0 0.25">
      <freejoint name="root"/>
      <!-- the capsule lies along the wheel axle (Nimm2). It touches walls and obstacles
           but not the floor: with equal body and wheel radii it would drag on the
           floor and hold the wheels off it; the two casters below carry it instead. -->
      <geom name="body" type="capsule" fromto="0 -0.25 0 0 0.25 0" size="0.25" mass="4"
            rgba=".2 .4 .8 1" contype="2" conaffinity="2"/>
      <site name="heading" type="box" pos="0.22 0 0.12" size="0.06 0.04 0.04" rgba=".95 .95 .95 1"/>
      <!-- frictionless casters (not in the reference): a two-wheeled body on one axle
           would otherwise pitch freely about the axle in MuJoCo (in ODE the capsule's
           own floor contact did this). priority="1" makes their condim 1 (no friction)
           win over the floor's: MuJoCo otherwise takes the larger condim and friction,
           and caster drag below the axle tips the body forward. -->
      <geom name="caster_front" type="sphere" pos="0.2 0 -0.2" size="0.05" mass="0.01"
            condim="1" priority="1" contype="1" conaffinity="1" rgba=".3 .3 .3 1"/>
      <geom name="caster_back" type="sphere" pos="-0.2 0 -0.2" size="0.05" mass="0.01"
            condim="1" priority="1" contype="1" conaffinity="1" rgba=".3 .3 .3 1"/>
      <!-- sphere wheels, as Nimm2's default (sphereWheels): stable point contact -->
      <body name="wheel_left" pos="0 0.56 0">
        <joint name="wheel_left" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="0.25" mass="0.2" friction="2 0.005 0.0001"
              rgba=".15 .15 .15 1" contype="3" conaffinity="3"/>
      </body>
      <body name="wheel_right" pos="0 -0.56 0">
        <joint name="wheel_right" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="0.25" mass="0.2" friction="2 0.005 0.0001"
              rgba=".15 .15 .15 1" contype="3" conaffinity="3"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- velocity motors: target = y * 12 rad/s, torque limited to 5 (reference). kv = 20
         makes the motor reach the target within a few control periods when free. -->
    <velocity name="motor_left" joint="wheel_left" kv="20" ctrlrange="-12 12" forcerange="-5 5"/>
    <velocity name="motor_right" joint="wheel_right" kv="20" ctrlrange="-12 12" forcerange="-5 5"/>
  </actuator>
</mujoco>
