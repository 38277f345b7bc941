# The compact 4-joint arm (compact4.xml, shaped like a Reach Alpha 5) as a MuJoCo plant.
# Loaded by undertow::plant::UnderwaterArmPlant::fromConfig; schema and units as paper_arm.yaml.
# Geometry, masses and fluid coefficients are in the MJCF; the drive constants are here.
# current_to_torque from `undertow_pipeline check-arm --config config/campaign/compact4.yaml`:
# base-motion peak torques 0.087 / 0.336 / 0.059 / ~0 N m (shoulder: 99 % static, buoyancy
# cancels 63 % of the weight) -> shoulder 0.336 / 0.7 A = 0.48 N m/A; the yaw and elbow,
# almost all dynamic, get room for a speed-up (peak ~0.5 A: 0.175, 0.12); the roll carries no
# load on a position path (tip on its axis), 0.10 keeps its loop like the others'.
# Friction values are plausible for a small geared joint, not measured.
plant:
  mjcf: compact4.xml
  timestep_s: 0.001
  integrator: RK4
  gravity_m_s2: [0.0, 0.0, -9.81]
  base_body: base_yaw
  base_position_m: [0.1, 0.0, 0.5]     # as in the MJCF
  tip_site: tip
  water:
    density_kg_m3: 1000.0
    viscosity_Pa_s: 0.0009
    fluidcoef: [0.5, 0.25, 1.5, 0.0, 0.0]   # as in the MJCF (lift terms off, see paper_arm.yaml)
    buoyancy: true
    added_mass_coefficient: 1.0
  joints:
    - {name: yaw, current_to_torque_Nm_per_A: 0.175, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-7,
       viscous_damping_Nm_s_per_rad: 0.05, coulomb_friction_Nm: 0.02, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
    - {name: shoulder, current_to_torque_Nm_per_A: 0.48, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-7,
       viscous_damping_Nm_s_per_rad: 0.05, coulomb_friction_Nm: 0.02, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
    - {name: elbow, current_to_torque_Nm_per_A: 0.12, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-7,
       viscous_damping_Nm_s_per_rad: 0.05, coulomb_friction_Nm: 0.02, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
    - {name: roll, current_to_torque_Nm_per_A: 0.10, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-7,
       viscous_damping_Nm_s_per_rad: 0.02, coulomb_friction_Nm: 0.01, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
