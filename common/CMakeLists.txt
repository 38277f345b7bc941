# Cores: plain C++17 on Eigen, no DDS. One library per component.
add_subdirectory(config)    # undertow::config   validated YAML (file, key, expectation in every error)
add_subdirectory(math)      # undertow::math     path, IK, time scales, ILC law, signature, synthesis
add_subdirectory(kinematics) # undertow::kinematics serial chains from MJCF/URDF: FK, Jacobian, IK, paths
add_subdirectory(planner)   # undertow::planner  time-optimal speed pattern (reachability + grid reference)
add_subdirectory(plant)     # undertow::plant    MuJoCo underwater arm + ground-truth inverse dynamics
add_subdirectory(gateway)   # undertow::trial, undertow::gateway_core (no MuJoCo), undertow::mujoco_backend
add_subdirectory(campaign)  # undertow::campaign in-process learning -> synthesis -> plan -> execution
add_subdirectory(bpl)       # undertow::bpl, undertow::bpl_backend  Reach BPL codec, transports, arm backend
add_subdirectory(persistence) # undertow::persistence durable state directory (atomic writes, checksums) + campaign records
add_subdirectory(metrics)   # undertow::metrics  metrics facade (atomic handles, catalog); no Prometheus
