# The Hero-1-class tricycle robot and its sources of error (seed section 2.2, DESIGN.md section 5).
# SI units everywhere: m, s, rad (angles written in degrees carry a _deg suffix).
# The simulator draws every random quantity from one generator seeded by its `seed` parameter.
body:
  radius: 0.2286            # m, 18 in across
  height: 0.508             # m, 20 in tall
  wheelbase: 0.25           # m, front (drive + steer) wheel to rear axle, L in theta' = v sin(a) / L
                            # base_link is the body centre, midway between rear axle and front wheel
drive:
  speeds:                   # m/s: the scheduler's ?drive-speed values (Figure 3.3), 1 ft = 0.3048 m
    slow: 0.06096           # 0.2 ft/s
    medium: 0.12192         # 0.4 ft/s
    fast: 0.3048            # 1.0 ft/s
  acceleration: 0.3         # m/s^2 while powered (speeding up or slowing to a lower speed)
coasting:                   # section 2.2.1: no brakes; after drive-off the robot coasts
  spread: 0.1               # relative sd of each coast's deceleration (drawn at drive-off)
  # the deceleration itself is per floor surface (surfaces.*.coast_deceleration):
  # coast distance = v^2 / (2 a_surface): FAST on tile 0.155 m, on carpet 0.052 m
slip:                       # traction: encoder distance = true wheel travel * (1 + bias) + noise
  bias_sd: 0.02             # sd of the per-run bias (wheel spin / slip on this floor, this robot)
  noise_sd: 0.005           # m per sqrt(m) travelled: white slip noise while powered
steering:                   # one stepper motor, counter zeroed at the left stop (section 2.2.1)
  max_angle_deg: 60.0       # wheel angle either side of straight ahead (stops at 33 steps = 59.4)
  rate_deg: 90.0            # deg/s the stepper turns (pulse rate = rate_deg / step_deg)
  step_deg: 1.8             # deg per stepper pulse
  lost_step_probability: 0.02   # a pulse that friction keeps from turning the wheel
  spurious_steps_per_m: 0.5     # unpulsed steps per metre travelled, at full lock (scales with
                                # |true angle| / max angle: the robot's own torques)
  spurious_base_per_m: 0.0      # unpulsed steps per metre at any angle (0 keeps straight runs clean)
  spurious_toward_center: 0.75  # fraction of unpulsed steps that turn the wheel toward straight
drift:                      # lateral drift, bounded as Figure 2.16, trending (footnote 6, 2.6.1)
  bound:                    # max lateral drift per distance travelled at each speed
    slow: 0.1
    medium: 0.15
    fast: 0.2
  bias_sd: 0.5              # per-run trend of the drift (before tanh squashing into the bound)
  walk_sd: 0.4              # per sqrt(m): slow random walk of the trend
  correlation_length: 3.0   # m: the walk's mean reversion (Ornstein-Uhlenbeck in distance)
  settle_length: 0.1        # m of travel over which the heading error follows a speed change
head:
  travel_deg: 350.0         # between hard stops, centred on straight ahead
  rate_deg: 18.0            # deg/s (Figure 1.14), the fastest the head turns
  error_sd_deg: 0.3         # sd of the true head angle about the counter after each move
sonar:
  height: 0.45              # m, H above the floor
  half_angle_deg: 10.0      # phi; cone of dispersion 2 phi; D_max = H / sin(phi) = 2.59 m
  min_range: 0.1016         # m, 4 in: nearer echoes read as min_range
  ping_time: 0.1            # s one ping takes (reading published this long after emission)
  rays: 21                  # rays in the fan across 2 phi (1 deg apart: a 10 cm post at D_max
                            # subtends 2.2 deg)
  offset: 0.0               # m from the head axis (body centre) to the transducer along the beam
  accuracy_relative: 0.01   # epsilon: sd of the reading = max(absolute, relative * range)
  accuracy_absolute: 0.003  # m
  specular_max_incidence_deg: 30.0   # walls marked specular return nothing above this incidence
surfaces:                   # floor surfaces a map may name
  tile:
    coast_deceleration: 0.3     # m/s^2 after drive-off
    floor_echo_probability: 0.0 # smooth: the beam glances off, nothing returns beyond D_max
  carpet:
    coast_deceleration: 0.9
    floor_echo_probability: 0.8 # rough: the floor at D_max often echoes (section 2.2.2 note 1)
