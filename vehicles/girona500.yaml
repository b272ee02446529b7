# Girona 500 AUV (University of Girona), as UWSim models it. Default vehicle.
#
# Sources:
# - Rigid body, added mass, damping, buoyancy, thruster gain/lag/coefficient:
#   UWSim, underwater_vehicle_dynamics/config/dynamics_g500.yaml
#   (github.com/uji-ros-pkg/underwater_simulation), the simulator the paper's authors
#   (Wu et al., IROS 2019) trained in.
# - Thruster placement: UWSim's allocation matrix uses lever arms of 0.4 m for the
#   surge pair (yaw) and 0.35 m for the heave pair (pitch), and no cross couplings;
#   the positions below reproduce exactly that matrix. (Stonefish's positions are in
#   girona500_stonefish.yaml.)
# - Hull footprint: 1.5 m long, 1.0 m wide (Ribas et al., "Girona 500 AUV: from
#   survey to intervention", IEEE/ASME Trans. Mechatronics 17(1), 2012).
#
# Body frame: Fossen's FRD (x forward, y starboard, z down), origin at the body
# origin; SI units. The thruster order is the order of thrusters/setpoints.
name: girona500
mass_kg: 98.0
center_of_gravity_m: [0.0, 0.0, 0.05]   # 5 cm below the centre of buoyancy: self-righting
center_of_buoyancy_m: [0.0, 0.0, 0.0]
# About the body origin, as UWSim uses it.
inertia_kg_m2:
  - [8.0, 0.0, 0.0]
  - [0.0, 8.0, 0.0]
  - [0.0, 0.0, 8.0]
added_mass: [49.0, 49.0, 49.0, 0.0, 0.0, 0.0]
linear_damping: [0.0, 0.0, 0.0, 130.0, 130.0, 130.0]
quadratic_damping: [148.0, 148.0, 148.0, 180.0, 180.0, 180.0]
# UWSim: a sphere of radius 0.286 m in fresh water, 97.99 kg displaced: neutral to
# 0.01 % (0.1 N net weight).
buoyancy:
  sphere_radius_m: 0.286
  water_density_kg_m3: 1000.0
gravity_m_s2: 9.81
hull:
  length_m: 1.5
  width_m: 1.0
# Setpoint in [-1, 1] x 1500 -> propeller speed n (lag 0.2 s) -> thrust
# 6.835e-5 |n| n: 153.8 N at full setpoint.
thrusters:
  - name: surge_port
    position_m: [0.0, -0.4, 0.0]
    direction: [1.0, 0.0, 0.0]
    setpoint_gain: 1500.0
    time_constant_s: 0.2
    thrust_coefficient: 6.835e-5
  - name: surge_starboard
    position_m: [0.0, 0.4, 0.0]
    direction: [1.0, 0.0, 0.0]
    setpoint_gain: 1500.0
    time_constant_s: 0.2
    thrust_coefficient: 6.835e-5
  - name: heave_bow
    position_m: [0.35, 0.0, 0.0]
    direction: [0.0, 0.0, 1.0]      # positive setpoint pushes down (dive)
    setpoint_gain: 1500.0
    time_constant_s: 0.2
    thrust_coefficient: 6.835e-5
  - name: heave_stern
    position_m: [-0.35, 0.0, 0.0]
    direction: [0.0, 0.0, 1.0]
    setpoint_gain: 1500.0
    time_constant_s: 0.2
    thrust_coefficient: 6.835e-5
  - name: sway
    position_m: [0.0, 0.0, 0.0]
    direction: [0.0, 1.0, 0.0]      # positive setpoint pushes to starboard
    setpoint_gain: 1500.0
    time_constant_s: 0.2
    thrust_coefficient: 6.835e-5
# Sensors (typed and validated by auv_sensors; mounts in body FRD like the rest).
sensors:
  # Navigation sensors (auv_sim::navigation), seeded per episode, used by a scenario
  # with `navigation_noise: vehicle` (ideal, the exact state, is the default for now). Figures are of the class
  # of units a Girona 500 carries (Ribas et al. 2012: a DVL, an AHRS and a pressure
  # sensor), rounded from the manufacturers' published specifications: a 600 kHz
  # Teledyne RDI Explorer-class DVL (long-term accuracy about 0.4 % +- 0.2 cm/s,
  # bottom track to roughly 80 m), an Xsens MTi-300-class AHRS (roll/pitch 0.2-0.3 deg
  # RMS, heading about 1 deg RMS, gyro in-run bias about 10 deg/h, gyro noise
  # density about 0.01 deg/s/sqrt(Hz)), a Keller 33X-class pressure transmitter
  # (0.01-0.05 % of full scale). Check them against your own units' sheets.
  dvl:
    rate_hz: 10.0                    # one ping per control period
    noise_std_m_s: 0.005             # per ping, per axis
    scale_factor_std: 0.004          # 0.4 %: sound speed and alignment
    bias_std_m_s: 0.002
    max_altitude_m: 80.0
    dropout_probability: 0.01        # per ping
    dropout_mean_s: 0.3
  ahrs:
    rate_hz: 10.0
    attitude_noise_std_deg: 0.2
    heading_noise_std_deg: 0.3
    heading_bias_std_deg: 1.0
    heading_bias_walk_deg_sqrt_s: 0.02
    gyro_noise_std_deg_s: 0.03       # 0.01 deg/s/sqrt(Hz) over a 5 Hz band, rounded up
    gyro_bias_std_deg_s: 0.003       # about 10 deg/h
    gyro_bias_walk_deg_s_sqrt_s: 0.0005
    accel_noise_std_m_s2: 0.01
  pressure:
    rate_hz: 10.0
    noise_std_pa: 100.0              # about 1 cm of water
    water_density_kg_m3: 1000.0      # as the buoyancy section
  # Paper Fig. 3b: range beams on the front and both anterolateral sides.
  sonar:
    position_m: [0.75, 0.0, 0.0]     # at the nose: ranges are measured from the bow
    yaw_deg: 0.0
    beam_angles_deg: [-60.0, -30.0, 0.0, 30.0, 60.0]
    min_range_m: 0.1
    max_range_m: 10.0
    beam_width_deg: 3.0
    rays_per_beam: 3
    range_noise_std_m: 0.02
    dropout_probability: 0.0
    rate_hz: 10.0
  # Beyond the paper: an acoustic receiver (USBL head) ranging the pinger at the
  # waypoint being tracked (beacon models only; beacon_publisher).
  beacon:
    position_m: [0.0, 0.0, -0.3]     # on top of the hull
    max_range_m: 150.0
    range_noise_std_m: 0.1
    bearing_noise_std_deg: 2.0
    dropout_probability: 0.1
    rate_hz: 10.0
  # Paper Fig. 4b: a down-forward camera looking at the seabed ahead of the bow.
  camera:
    width: 320
    height: 240
    encoding: rgb8
    horizontal_fov_deg: 70.0
    position_m: [0.6, 0.0, 0.3]      # under the bow
    pitch_down_deg: 45.0
    rate_hz: 10.0
    noise_std_dn: 2.0
    blur_sigma_px: 0.7
    gamma: 2.2
