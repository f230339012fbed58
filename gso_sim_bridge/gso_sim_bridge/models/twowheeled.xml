<!-- TwoWheeled: LpzRobots' Nimm2 in its default configuration (nimm2.cpp, size 1, sphere
     wheels, no bumpers, no IR). Reference values: body capsule radius 0.25 m, segment
     0.5 m, 4 kg, its axis along the driving direction (x), its bottom at wheel height so
     it touches the floor and drags (plastic on plastic: mu 0.8 * 0.8 = 0.64); wheels:
     spheres radius 0.25 m, 0.2 kg, at y = +-0.35 m (track 0.70 m), rubber on plastic
     mu 3 * 0.8 = 2.4; velocity motors, target y * 12 rad/s, torque limit 5 N m.
     Friction: every contact of the robot is normal-only here (condim 1); its friction is
     ODE's law with LpzRobots' surfaces (Coulomb with force-dependent slip, ODE's box
     approximation), computed by our code at every physics step (mujoco_robots.py). With
     MuJoCo's own soft friction the dragging capsule made the robot hop (no floor contact
     in a third of the steps) and moved its load onto the body while driving (76/12/12 %),
     and it drove (1, 1) at 1.0 m/s where ODE drives 2.9 m/s (docs/physics.md).
     Where MuJoCo needs something else, the reason is written at the number. -->
<mujoco model="twowheeled">
  <compiler angle="radian" autolimits="true"/>
  <!-- 1 ms physics step, 10 substeps per 10 ms control period: the explicit friction of
       a wheel (slip 0.01 m/(s N) on a wheel whose rim weighs 0.08 kg) needs steps below
       1.6 ms to be stable, and a turn with one slow wheel still changed from 2 ms to 1 ms
       (docs/physics.md). -->
  <option timestep="0.001" integrator="implicitfast"/>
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
      <!-- Contact softness. ODE in LpzRobots makes every contact here a spring of
           kp = 100 * 40 * 40 / (40 + 40) = 2000 N/m (plastic and rubber both have hardness
           40), so at rest the robot sinks ~5.4 mm and the load splits as between four
           equal springs: the capsule's two end contacts carry ~half, each wheel ~a quarter.
           MuJoCo's solref is a time constant scaled by each contact's effective mass, not
           a spring in N/m, so the two time constants below were chosen to give the same
           rest state, measured: sinking 5.1 mm, capsule 22.3 N, wheels 10.4 N each of
           43.2 N (tests/test_robots.py checks the split, at rest and driving).
           priority="1" makes the robot's condim and softness win over the floor's. -->
      <geom name="body" type="capsule" fromto="-0.25 0 0 0.25 0 0" size="0.25" mass="4"
            rgba=".2 .4 .8 1" contype="3" conaffinity="3" priority="1" condim="1"
            solref="0.2 1"/>
      <site name="heading" type="box" pos="0.45 0 0.12" size="0.06 0.04 0.04" rgba=".95 .95 .95 1"/>
      <!-- sphere wheels (Nimm2's default, sphereWheels); they overlap the capsule, which
           MuJoCo, as ODE's robot space, does not collide (parent and child bodies). -->
      <body name="wheel_left" pos="0 0.35 0">
        <joint name="wheel_left" type="hinge" axis="0 1 0"/>
        <geom name="wheel_left" type="sphere" size="0.25" mass="0.2" priority="1" condim="1"
              solref="0.13 1"
              rgba=".15 .15 .15 1" contype="3" conaffinity="3"/>
      </body>
      <body name="wheel_right" pos="0 -0.35 0">
        <joint name="wheel_right" type="hinge" axis="0 1 0"/>
        <geom name="wheel_right" type="sphere" size="0.25" mass="0.2" priority="1" condim="1"
              solref="0.13 1"
              rgba=".15 .15 .15 1" contype="3" conaffinity="3"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- velocity motors: target = y * 12 rad/s, torque limited to 5 N m (reference; ODE's
         angular motor reaches the target at once within its force limit). kv = 20 makes
         the free wheel reach the target within one physics step. -->
    <velocity name="motor_left" joint="wheel_left" kv="20" ctrlrange="-12 12" forcerange="-5 5"/>
    <velocity name="motor_right" joint="wheel_right" kv="20" ctrlrange="-12 12" forcerange="-5 5"/>
  </actuator>
</mujoco>
