<!-- A 6-joint underwater arm with a spherical-like wrist (yaw, pitch, pitch, roll, pitch, roll),
     proportions of a Reach Bravo 7 without its jaw (reach ~0.8 m): the kinematics of
     six_joint.urdf exactly (same joints, placements, limits and tip), plus geoms and masses for
     the plant. Lengths, masses (8.7 kg in air, ~5.2 kg of displaced water: ~3.5 kg in water) and
     limits are estimates shaped after the vendor's published figures, not vendor data.
     Plant constants: six_joint.yaml. Campaign: config/campaign/six_joint.yaml. -->
<mujoco model="six_joint">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <default>
    <geom type="box" fluidshape="ellipsoid" fluidcoef="0.5 0.25 1.5 0 0" contype="0" conaffinity="0"/>
    <joint type="hinge"/>
  </default>
  <worldbody>
    <body name="l1" pos="0 0 0.4">
      <joint name="j1" axis="0 0 1" range="-3.05 3.05"/>
      <geom name="l1" pos="0.023 0 0.06" size="0.045 0.045 0.06" mass="1.8"/>
      <body name="l2" pos="0.046 0 0.12">
        <joint name="j2" axis="0 -1 0" range="-1.6 1.6"/>
        <geom name="l2" pos="0.1465 0 0.02" size="0.16 0.04 0.04" mass="3.0"/>
        <body name="l3" pos="0.293 0 0.04">
          <joint name="j3" axis="0 -1 0" range="-2.8 0.3"/>
          <geom name="l3" pos="0.05 0 -0.01" size="0.06 0.04 0.035" mass="1.2"/>
          <body name="l4" pos="0.1 0 -0.02">
            <joint name="j4" axis="1 0 0" range="-3.05 3.05"/>
            <geom name="l4" pos="0.095 0 0" size="0.1 0.035 0.035" mass="1.6"/>
            <body name="l5" pos="0.19 0 0">
              <joint name="j5" axis="0 -1 0" range="-2.0 2.0"/>
              <geom name="l5" pos="0.03 0 0" size="0.035 0.03 0.03" mass="0.6"/>
              <body name="l6" pos="0.06 0 0">
                <joint name="j6" axis="1 0 0"/>
                <geom name="l6" pos="0.045 0 0" size="0.05 0.025 0.025" mass="0.5"/>
                <site name="tip" pos="0.09 0 0" euler="0 0.3 0" size="0.005"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" gear="1"/>
    <motor name="m2" joint="j2" gear="1"/>
    <motor name="m3" joint="j3" gear="1"/>
    <motor name="m4" joint="j4" gear="1"/>
    <motor name="m5" joint="j5" gear="1"/>
    <motor name="m6" joint="j6" gear="1"/>
  </actuator>
</mujoco>
