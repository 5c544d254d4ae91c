# The Hero-1-class tricycle robot and its sources of error (seed section 2.2, docs/simulator.md).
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
  spurious_steps_per_m: 0.5     # lasting unpulsed steps per metre rolled at full lock, scaling
                                # with |true angle| / max angle (the tyre's aligning torque grows
                                # with the angle; none at straight)
  spurious_toward_center: 0.75  # fraction of those that turn the wheel toward straight
  kick_per_m: 1.0               # knocks per metre rolled at any angle, straight too: a bump turns
                                # the wheel one step aside without a pulse ...
  kick_length: 0.03             # m: ... and the stepper's holding torque pulls it back after this
                                # roll; the heading a knock costs is taken from the drift budget,
                                # so Figure 2.16's bound still holds
drift:                      # lateral drift, bounded as Figure 2.16, trending (footnote 6, 2.6.1)
  bound:                    # max lateral drift per distance travelled at each speed, on every
                            # course (measured from the last steering command or placement)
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
  error_sd_deg: 0.3         # sd of a fresh error of the true head angle after each move
  slip_sd_deg: 0.05         # sd per move of slipped steps that add up until the next homing
                            # (turning to the left stop): after 100 moves about 0.5 deg
sonar:
  height: 0.45              # m, H above the floor
  half_angle_deg: 10.0      # phi; cone of dispersion 2 phi; D_max = H / sin(phi) = 2.59 m
  min_range: 0.1016         # m, 4 in: nearer echoes read as min_range
  ping_time: 0.1            # s one ping takes (reading published this long after emission)
  rays: 21                  # rays in the fan across 2 phi, 1 deg apart: 4.5 cm apart at D_max,
                            # so a 10 cm post there takes 2 rays (11 rays, 10 cm apart, is the
                            # least that cannot miss it: arc D_max * 2 phi / (rays - 1) <= 0.1 m)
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
