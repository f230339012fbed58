<!-- SPHERICAL: a ball shell with three internal masses on orthogonal sliders
     (LpzRobots Sphererobot3Masses). Reference values: shell a solid sphere, diameter 1 m,
     mass 0.3 kg; masses 1.0 kg each; slider range +-0.2 * diameter, stops at 1.3 x that.
     The masses are driven by LpzRobots' PID slider servo, computed by our code
     (servo.py, the same for ODE and MuJoCo) every 10 ms and given to MuJoCo as a force
     (the motors below). Numbers that differ from LpzRobots' are explained where they
     stand (docs/physics.md: the calibration against the ODE robot). -->
<mujoco model="spherical">
  <compiler angle="radian" autolimits="true"/>
  <!-- 2.5 ms physics step, 4 substeps per 10 ms control period: ODE in LpzRobots ran
       at 10 ms, but MuJoCo's soft contacts on a rolling ball are smoother and the
       servo (kp 100 on 1 kg) stable with a finer step. -->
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
    <body name="robot" pos="0 0 0.5">
      <freejoint name="root"/>
      <!-- plastic on plastic: mu 0.8 * 0.8; no rolling or torsional friction (condim 3:
           ODE makes one contact point without either). priority="1": the shell's
           friction wins over the floor's (MuJoCo otherwise takes the pair's larger one).
           MuJoCo's default contact softness: ODE's contact spring (kp 2000 N/m, kd 25 N s/m)
           lets the ball sink 1.7 cm at rest, this one 0.02 cm; matching the sinking (a
           time constant of 0.3 s) or ODE's natural frequency and damping changes the free
           run's speed distribution by less than 3 % (docs/physics.md), so it stays. -->
      <geom name="shell" type="sphere" size="0.5" mass="0.3" priority="1"
            rgba=".85 .75 .2 .35" contype="3" conaffinity="3" condim="3"
            friction="0.64 0 0"/>
      <!-- axis markers (massless sites): red = axis 1, green = axis 2, blue = axis 3 -->
      <site name="axis1" type="capsule" fromto="-0.48 0 0 0.48 0 0" size="0.012" rgba=".9 .1 .1 1"/>
      <site name="axis2" type="capsule" fromto="0 -0.48 0 0 0.48 0" size="0.012" rgba=".1 .8 .1 1"/>
      <site name="axis3" type="capsule" fromto="0 0 -0.48 0 0 0.48" size="0.012" rgba=".1 .2 .9 1"/>
      <!-- slider stops at 1.3 x the 0.2 m servo range (OneAxisServo's joint limit) -->
      <body name="mass1">
        <joint name="slider1" type="slide" axis="1 0 0" range="-0.26 0.26"/>
        <geom name="mass1" type="sphere" size="0.07" mass="1.0" rgba=".9 .1 .1 1" contype="0" conaffinity="0"/>
      </body>
      <body name="mass2">
        <joint name="slider2" type="slide" axis="0 1 0" range="-0.26 0.26"/>
        <geom name="mass2" type="sphere" size="0.07" mass="1.0" rgba=".1 .8 .1 1" contype="0" conaffinity="0"/>
      </body>
      <body name="mass3">
        <joint name="slider3" type="slide" axis="0 0 1" range="-0.26 0.26"/>
        <geom name="mass3" type="sphere" size="0.07" mass="1.0" rgba=".1 .2 .9 1" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- the servo's force on the mass along its axis, N (servo.pid_force, limited to its
         KP = mass * motorpowerfactor = 100 N by default) -->
    <motor name="servo1" joint="slider1" gear="1" ctrlrange="-1000 1000"/>
    <motor name="servo2" joint="slider2" gear="1" ctrlrange="-1000 1000"/>
    <motor name="servo3" joint="slider3" gear="1" ctrlrange="-1000 1000"/>
  </actuator>
</mujoco>
