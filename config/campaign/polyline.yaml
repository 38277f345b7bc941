# The paper's experiment on a polyline path with an interior stop (the arm
# comes to rest at the middle waypoint: PolylinePath, cartesian_path.hpp), in
# the paper arm's workspace around path (16). Everything else as paper.yaml.
extends: paper.yaml
campaign:
  path:
    kind: polyline
    duration_s: 1.8
    waypoints:
      - [0.35, -0.25, 0.75]
      - [0.42, 0.0, 0.68]
      - [0.35, 0.25, 0.75]
