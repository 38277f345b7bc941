<!-- A 7-joint redundant test arm (roll-pitch-roll-pitch-roll-pitch-roll, shoulder/elbow/
     wrist layout of common 7-DOF arms, reach ~0.9 m). Kinematics test model only (no
     actuators tuned): exercises quat, axisangle, joint anchors (pos), childclass and
     nested defaults in radians. -->
<mujoco model="seven_joint">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <joint type="hinge" range="-2.9 2.9"/>
    <default class="pitch">
      <joint axis="0 1 0" range="-2.0 2.0"/>
    </default>
  </default>
  <worldbody>
    <body name="b1" pos="0 0 0.3" quat="0.9238795325 0 0 0.3826834324">
      <joint name="j1" axis="0 0 1"/>
      <body name="b2" pos="0 0 0.2" childclass="pitch">
        <joint name="j2" pos="0 0 0.02"/>
        <body name="b3" pos="0 0 0.2">
          <joint name="j3" class="main" axis="0 0 1"/>
          <body name="b4" pos="0 0.0 0.2" axisangle="0 0 1 0.3">
            <joint name="j4" pos="0.01 0 0" range="-2.5 0.2"/>
            <body name="b5" pos="0 0 0.2">
              <joint name="j5" class="main" axis="0 0 1"/>
              <body name="b6" pos="0 0 0.15">
                <joint name="j6"/>
                <body name="b7" pos="0 0 0.05">
                  <joint name="j7" class="main" axis="0 0 2"/>
                  <site name="tip" pos="0 0.01 0.08" quat="0 1 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
