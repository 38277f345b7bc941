# compact4.yaml on a joint-space path: two waypoints of the four joints, straight in
# joint space between them, rest-to-rest with the quintic blend (path.kind
# joint_waypoints, math/cartesian_path.hpp sampleJointWaypointPath: no IK; the tip
# follows their forward kinematics). More waypoints stop the arm at each one. With a
# third waypoint ([0.1, -0.5, -0.8, 0.4] in the middle) compact4's rest-model windows,
# tuned on its straight line, left the yaw 1.19 x its limit coming to the end (README).
extends: compact4.yaml
campaign:
  arm:
    q_start: [-0.3, -0.7, -0.5, 0.0]
  path:
    kind: joint_waypoints
    duration_s: 1.8
    waypoints:
      - [-0.3, -0.7, -0.5, 0.0]
      - [0.4, -0.5, -0.8, 0.4]
