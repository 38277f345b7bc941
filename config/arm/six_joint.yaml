# The 6-joint arm (six_joint.xml, proportions of a Reach Bravo 7) as a MuJoCo plant.
# Loaded by undertow::plant::UnderwaterArmPlant::fromConfig; schema and units as paper_arm.yaml.
# Geometry, masses and fluid coefficients are in the MJCF; the drive constants are here.
# current_to_torque from `undertow_pipeline check-arm --config config/campaign/six_joint.yaml`
# base-motion peak torques 1.68 / 7.77 / 2.10 / 0.09 / 0.44 / 0.08 N m (j2: 98 % static, buoyancy
# cancels 57 % of the weight; j1 92 % dynamic) -> 0.7 A peak on the loaded joints j2, j3, j5
# (11.1, 3.0, 0.62 N m/A) and ~0.5 A on the dynamic ones j1, j4, j6 (3.35, 0.19, 0.16): room
# for a speed-up. Friction values are plausible for geared joints, not measured.
plant:
  mjcf: six_joint.xml
  timestep_s: 0.001
  integrator: RK4
  gravity_m_s2: [0.0, 0.0, -9.81]
  base_body: l1
  base_position_m: [0.0, 0.0, 0.4]     # as in the MJCF
  tip_site: tip
  water:
    density_kg_m3: 1000.0
    viscosity_Pa_s: 0.0009
    fluidcoef: [0.5, 0.25, 1.5, 0.0, 0.0]   # as in the MJCF (lift terms off, see paper_arm.yaml)
    buoyancy: true
    added_mass_coefficient: 1.0
  joints:
    - {name: j1, current_to_torque_Nm_per_A: 3.35, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-6,
       viscous_damping_Nm_s_per_rad: 0.2, coulomb_friction_Nm: 0.05, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
    - {name: j2, current_to_torque_Nm_per_A: 11.1, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-6,
       viscous_damping_Nm_s_per_rad: 0.2, coulomb_friction_Nm: 0.05, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
    - {name: j3, current_to_torque_Nm_per_A: 3.0, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-6,
       viscous_damping_Nm_s_per_rad: 0.2, coulomb_friction_Nm: 0.05, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
    - {name: j4, current_to_torque_Nm_per_A: 0.19, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-6,
       viscous_damping_Nm_s_per_rad: 0.2, coulomb_friction_Nm: 0.05, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
    - {name: j5, current_to_torque_Nm_per_A: 0.62, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-6,
       viscous_damping_Nm_s_per_rad: 0.2, coulomb_friction_Nm: 0.05, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
    - {name: j6, current_to_torque_Nm_per_A: 0.16, gear_ratio: 100.0, rotor_inertia_kg_m2: 1.0e-6,
       viscous_damping_Nm_s_per_rad: 0.2, coulomb_friction_Nm: 0.05, coulomb_smoothing_rad_s: 0.01, current_limit_A: 1.0}
