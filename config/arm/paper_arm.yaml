# The paper's 3-DOF underwater arm (Table I) as a MuJoCo plant.
# Loaded by undertow::plant::UnderwaterArmPlant::fromConfig. Geometry and link masses
# are in the MJCF; every other physical constant is here and overrides the MJCF.
# Another arm: point `mjcf` at its model and list one `joints` entry per actuated joint
# (MJCF order; each joint driven by one <motor> actuator in the same order).
plant:
  mjcf: paper_arm.xml            # relative to this file
  timestep_s: 0.001              # RK4 is stable here with a 3-5x margin (unstable from ~5 ms)
  integrator: RK4                # RK4 | Euler | implicit
  gravity_m_s2: [0.0, 0.0, -9.81]
  base_body: link1               # body whose position is set to base_position_m
  base_position_m: [0.12, 0.0, 0.472]   # yaw-axis foot, world frame (arm_kinematics.hpp)
  tip_site: tip
  water:
    density_kg_m3: 1000.0
    viscosity_Pa_s: 0.0009
    # MuJoCo ellipsoid fluid model per geom: blunt drag, slender drag, angular drag,
    # Kutta lift, Magnus lift. The lift terms are off: MuJoCo 2.2.2's implementation
    # is not exactly quadratic in speed and breaks the time-scale structure (S) of the
    # ground truth by ~1.4e-3 N m (with them off: ~1e-10 N m). The model-free method
    # does not need (S) to be exact; the ground truth does, to be a reference.
    fluidcoef: [0.5, 0.25, 1.5, 0.0, 0.0]
    buoyancy: true               # rho V g at each fluid geom's centre of volume
    # Added inertia (isotropic approximation, see underwater_arm_plant.hpp):
    # m_a = C_a rho V per link, m_a L^2/12 about the transverse axes. 0 disables.
    added_mass_coefficient: 1.0
  # Drive: Table I gear 1:50; input is motor current [A]; joint torque = current_to_torque * current.
  # current_to_torque is chosen so the base motion (path (16), T1 = 1.8 s) peaks at
  # ~0.7 A on its busiest joint (tests/plant/plant_test.cpp measures it from
  # mj_inverse along the base path and checks this value). The motor torque constant it
  # implies is current_to_torque / gear_ratio (here 0.117 N m/A).
  # Measured: base-motion peak joint torques 1.346, 4.095, 0.915 N m (joint 2 busiest,
  # mostly holding its net weight) -> 4.0951 / 0.7 = 5.850 N m/A.
  # Friction values are plausible for a small geared DC joint, not measured.
  joints:
    - name: j1
      current_to_torque_Nm_per_A: 5.850
      gear_ratio: 50.0
      rotor_inertia_kg_m2: 1.0e-6        # armature = rotor_inertia * gear_ratio^2
      viscous_damping_Nm_s_per_rad: 0.2
      coulomb_friction_Nm: 0.1           # smooth: Fc tanh(qd / eps), not frictionloss
      coulomb_smoothing_rad_s: 0.01
      current_limit_A: 1.0               # the paper's limit (19); informative here
    - name: j2
      current_to_torque_Nm_per_A: 5.850
      gear_ratio: 50.0
      rotor_inertia_kg_m2: 1.0e-6
      viscous_damping_Nm_s_per_rad: 0.2
      coulomb_friction_Nm: 0.1
      coulomb_smoothing_rad_s: 0.01
      current_limit_A: 1.0
    - name: j3
      current_to_torque_Nm_per_A: 5.850
      gear_ratio: 50.0
      rotor_inertia_kg_m2: 1.0e-6
      viscous_damping_Nm_s_per_rad: 0.2
      coulomb_friction_Nm: 0.1
      coulomb_smoothing_rad_s: 0.01
      current_limit_A: 1.0
