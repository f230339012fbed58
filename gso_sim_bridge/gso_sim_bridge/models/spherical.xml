<!-- SPHERICAL: a ball shell with three internal masses on orthogonal sliders
     (LpzRobots Sphererobot3Masses). Reference values: shell diameter 1 m, mass 0.3 kg;
     masses 1.0 kg each; slider range +-0.2 * diameter; position servo P = mass * 100,
     force limited to P. Numbers that differ are explained where they stand. -->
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
      <!-- condim 6 adds a small rolling resistance (ODE's sphere in LpzRobots lost
           energy in contact; without it the ball would roll on forever). -->
      <geom name="shell" type="sphere" size="0.5" mass="0.3" shellinertia="true"
            rgba=".85 .75 .2 .35" contype="3" conaffinity="3" condim="6"
            friction="1 0.005 0.002"/>
      <!-- axis markers (massless sites): red = axis 1, green = axis 2, blue = axis 3 -->
      <site name="axis1" type="capsule" fromto="-0.48 0 0 0.48 0 0" size="0.012" rgba=".9 .1 .1 1"/>
      <site name="axis2" type="capsule" fromto="0 -0.48 0 0 0.48 0" size="0.012" rgba=".1 .8 .1 1"/>
      <site name="axis3" type="capsule" fromto="0 0 -0.48 0 0 0.48" size="0.012" rgba=".1 .2 .9 1"/>
      <!-- slider stops at 0.22 m: "a little beyond" the 0.2 m servo range -->
      <body name="mass1">
        <joint name="slider1" type="slide" axis="1 0 0" range="-0.22 0.22"/>
        <geom type="sphere" size="0.07" mass="1.0" rgba=".9 .1 .1 1" contype="0" conaffinity="0"/>
      </body>
      <body name="mass2">
        <joint name="slider2" type="slide" axis="0 1 0" range="-0.22 0.22"/>
        <geom type="sphere" size="0.07" mass="1.0" rgba=".1 .8 .1 1" contype="0" conaffinity="0"/>
      </body>
      <body name="mass3">
        <joint name="slider3" type="slide" axis="0 0 1" range="-0.22 0.22"/>
        <geom type="sphere" size="0.07" mass="1.0" rgba=".1 .2 .9 1" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- position servo: kp = mass * 100, force limited to kp (reference). kv = 10 adds
         the damping of LpzRobots' PID derivative term / speed limit (0.5 of critical
         damping for 1 kg), so the masses do not ring. -->
    <position name="servo1" joint="slider1" kp="100" kv="10" ctrlrange="-0.2 0.2" forcerange="-100 100"/>
    <position name="servo2" joint="slider2" kp="100" kv="10" ctrlrange="-0.2 0.2" forcerange="-100 100"/>
    <position name="servo3" joint="slider3" kp="100" kv="10" ctrlrange="-0.2 0.2" forcerange="-100 100"/>
  </actuator>
</mujoco>
