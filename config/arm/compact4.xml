<!-- A compact 4-joint underwater arm with link offsets, shaped like a Reach Alpha 5
     (yaw, two pitches with 20-40 mm offsets, wrist roll; jaws not modelled).
     Dimensions are estimates from the vendor's published outline drawing, rounded
     (total reach ~0.40 m), masses estimated from the ~1.1 kg (in air) arm; not measured.
     Written in degrees (MuJoCo's default compiler angle) to exercise that path:
     ranges and eulers below are degrees. The same arm as URDF: compact4.urdf. -->
<mujoco model="compact4">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" density="1000" viscosity="0.0009" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom type="box" fluidshape="ellipsoid" fluidcoef="0.5 0.25 1.5 0 0" contype="0" conaffinity="0"/>
    <default class="pitch">
      <joint type="hinge" axis="0 -1 0" range="-90 90"/>
    </default>
  </default>
  <worldbody>
    <body name="base_yaw" pos="0.1 0 0.5">
      <joint name="yaw" axis="0 0 1" range="-175 175"/>
      <geom name="base_yaw" pos="0 0 0.023" size="0.02 0.02 0.023" mass="0.34"/>
      <body name="upper_arm" pos="0 0 0.046">
        <joint name="shoulder" class="pitch"/>
        <geom name="upper_arm" pos="0.01 0 0.075" size="0.02 0.02 0.075" mass="0.32"/>
        <body name="forearm" pos="0.020 0 0.150" euler="0 0 0">
          <joint name="elbow" class="pitch" range="-150 10"/>
          <geom name="forearm" pos="0.02 0 -0.01" size="0.02 0.02 0.02" mass="0.14"/>
          <body name="wrist" pos="0.040 0 -0.020">
            <joint name="roll" axis="1 0 0"/>
            <geom name="wrist" pos="0.06 0 0" size="0.06 0.02 0.02" mass="0.30"/>
            <site name="tip" pos="0.120 0 0" size="0.005"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m_yaw" joint="yaw" gear="1"/>
    <motor name="m_shoulder" joint="shoulder" gear="1"/>
    <motor name="m_elbow" joint="elbow" gear="1"/>
    <motor name="m_roll" joint="roll" gear="1"/>
  </actuator>
</mujoco>
