# HVTIR on the paper's 3 m laboratory line (Tables 1-2), resolved as in MODEL.md.
# SI units: kg, m, s, N, rad; the unit of every value is in its comment.
gravity: 9.81                 # m/s^2

robot:
  rotor_component:            # blades + motor, one per rotor a..d
    mass: 0.2                 # kg, m_r1
    stiffness: 8.6e+6          # N/m, K_r1 (component to its arm)
    damping: 16.0             # N*s/m, C_r1
  rotor_arm:                  # rotorcraft arm, one per rotor
    mass: 0.3                 # kg, m_r2
    stiffness: 2.35e+6         # N/m, K_r2 (arm to body point A..D)
    damping: 56.0             # N*s/m, C_r2
  body:
    mass: 6.8                 # kg, m_B
    width: 0.32               # m, w in J = m_B (w^2 + h^2) / 12
    height: 0.12              # m, h in J (assumed)
    arm_length: 0.32          # m, l; body points sit at r = l*sqrt(2)/2 from the centre
  gripper:                    # landing gripper, one per side e, f
    mass: 1.2                 # kg, m_g1
    stiffness: 29.0e+6         # N/m, K_g1 (gripper to its arm)
    damping: 485.0            # N*s/m, C_g1
  gripper_arm:
    mass: 0.8                 # kg, m_g2
    stiffness: 7.1e+6          # N/m, K_g2 (arm to body point E/F)
    damping: 380.0            # N*s/m, C_g2
  hang_depth: 0.4             # m, robot CoG below the line: roll restoring m g d (assumed)

contact:                      # gripper-line contact (the paper's unused K_B, C_B; assumed)
  stiffness: 35.3e+6           # N/m, K_c
  damping: 46.0               # N*s/m, C_c

line:
  span: 3.0                   # m, tower to tower
  segments: 3                 # unit segments of span/segments = 1 m
  mass_per_length: 1.402      # kg/m, mu (23.8 mm steel-cored aluminium)
  segment_stiffness: 416330.0 # N/m per segment of reference_length, K_l
  segment_damping: 25.963     # N*s/m per segment of reference_length, C_l
  reference_length: 1.0       # m, L_ref
  contact_positions: [1.0, 2.0]  # m, arc position of grippers e and f from the first tower

rotors:
  diameter: 0.762             # m, D_p
  lift_coefficient: 0.1       # dimensionless C_F (assumed)
  air_temperature: 15.0       # degC, T_t
  air_pressure: 101325.0      # Pa, P_a
  standard_density: 1.293     # kg/m^3, rho_0
  hover_lift: 31.85           # N per rotor at hover (paper Fig. 11): hover ~174.4 rad/s
  unbalance_amplitude: 1.0    # N, A at hover speed, scales with (speed/hover)^2
  unbalance_phases: [0.0, 0.0, 0.0, 0.0]  # rad, gamma_a..gamma_d (in phase: worst case)
