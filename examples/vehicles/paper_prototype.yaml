# The 4WIS/4WID prototype of the paper ("Investigation of Steering Angle Influence on the Velocities of
# Four Independently Driven Wheels for a Mobile Robot"): Table 1 and the text give
# L, W, R_w, the 1:15 worm gears, the 600 ppr encoders through a 1:2 gear, the
# Nema 86 steppers and the Arduino Mega. Values marked "assumed" are not in the
# paper; they are plausible for that hardware and documented in
# docs/vehicle-profile.md. Angles in degrees, everything else SI.
name: paper_prototype

geometry:
  wheelbase_m: 0.5            # paper Table 1, L
  track_m: 0.44               # paper Table 1, W
  wheel_radius_m: 0.065       # paper text, R_w
  wheel_width_m: 0.06         # assumed: hub-motor tyre
  footprint_length_m: 0.8     # paper: 800 x 600 mm deck
  footprint_width_m: 0.6
  ground_clearance_m: 0.25    # assumed

steering:
  angle_min_deg: -60          # assumed: linkage-bar travel of the wheel yoke
  angle_max_deg: 60
  rate_max_deg_s: 90          # assumed: 225 rpm at the stepper through 1:15
  accel_max_deg_s2: 360       # assumed: ramp the Nema 86 without losing steps
  backlash_deg: 0.5           # assumed: worm gear + linkage play (paper names backlash as an error source)

stepper:
  steps_per_rev: 200          # Nema 86: 1.8 degree full step
  microsteps: 8               # assumed driver setting
  gear_ratio: 15              # paper: 1:15 worm-and-gear reducer
  max_step_rate_hz: 8000      # assumed: per-axis pulse rate the Mega firmware generates

drive:
  max_speed_mps: 5.0          # assumed: 300 W hub motor, ~735 rpm on R_w = 0.065 m
  max_accel_mps2: 2.0         # assumed
  motor_time_constant_s: 0.15 # assumed: first-order hub motor + driver

encoder:
  ppr: 600                    # paper: 600 ppr optical quadrature encoder
  quadrature: 4               # both edges of both channels
  gear_ratio: 2               # paper: 1:2 speed-up spur gear to the encoder

control:
  tick_hz: 100                # assumed PID rate on the Mega
  pid_kp: 0.25                # assumed, duty per m/s of error
  pid_ki: 1.5                 # assumed
  pid_kd: 0.0
  pid_output_limit: 1.0

mode_speed_limits:
  counter_phase_mps: 2.8      # the paper runs counter-phase at 2.778 m/s on the bench
  crab_mps: 3.5               # paper: crab for higher-speed lane shifts
  general_4ws_mps: 2.8
  front_ackermann_mps: 3.5
  pivot_yaw_rate_radps: 1.0

# Optional: where the robot may drive backwards (its sensors decide). Left
# out, as here written out: lanes forwards, at most 3 m backwards at a time in
# transitions, and a metre backwards counted as a second when plans compare.
driving:
  reverse: transitions        # anywhere | transitions (lanes forwards) | never
  max_reverse_m: 3.0          # with transitions: the longest reverse stretch
  reverse_cost_s_per_m: 1.0   # reversing must save this much time per metre

# Optional: how the robot meets the ground, for the simulator's tyre model
# (docs/vehicle-profile.md, "dynamics"). All assumed; these are the defaults.
dynamics:
  mass_kg: 45
  yaw_inertia_kgm2: 3.75
  cog_height_m: 0.30
  cog_x_m: 0.0
  cog_y_m: 0.0
  cornering_stiffness_per_rad: 6.0
  longitudinal_stiffness: 10.0
  rolling_resistance: 0.04
  drive_force_max_n: 300

# Optional: the RTK-GNSS pose error the simulator's rtk condition draws
# (docs/vehicle-profile.md, "gnss"). Assumed; these are the defaults.
gnss:
  sigma_m: 0.012
  tau_s: 5
  white_sigma_m: 0.004
  heading_sigma_deg: 0.2
  float_sigma_m: 0.15
  float_tau_s: 30
  fix_losses_per_hour: 0
  float_duration_s: 20

# Optional: how far the footprint stays from an obstacle reported while the
# robot drives (docs/vehicle-profile.md, "safety"). Assumed; the default.
safety:
  obstacle_margin_m: 0.3
