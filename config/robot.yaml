# The Hero-1-class tricycle robot and its sources of error (seed section 2.2, DESIGN.md section 5).
# SI units everywhere: m, s, rad (angles written in degrees carry a _deg suffix).
# The simulator draws every random quantity from one generator seeded by its `seed` parameter.
body:
  radius: 0.2286            # m, 18 in across
  height: 0.508             # m, 20 in tall
  wheelbase: 0.25           # m, front (drive + steer) wheel to rear axle, L in theta' = v sin(a) / L
drive:
  speeds:                   # m/s: the scheduler's ?drive-speed values (Figure 3.3), 1 ft = 0.3048 m
    slow: 0.06096           # 0.2 ft/s
    medium: 0.12192         # 0.4 ft/s
    fast: 0.3048            # 1.0 ft/s
  acceleration: 0.3         # m/s^2 while powered
steering:
  max_angle_deg: 60.0       # wheel angle either side of straight ahead
  rate_deg: 90.0            # deg/s the stepper turns
  step_deg: 1.8             # deg per stepper pulse
head:
  travel_deg: 350.0         # between hard stops, centred on straight ahead
  rate_deg: 18.0            # deg/s (Figure 1.14)
sonar:
  height: 0.45              # m, H above the floor
  half_angle_deg: 10.0      # phi; cone of dispersion 2 phi; D_max = H / sin(phi) = 2.59 m
  min_range: 0.1016         # m, 4 in
  ping_time: 0.1            # s one ping takes
surfaces:                   # floor surfaces a map may name
  tile: {}
  carpet: {}
