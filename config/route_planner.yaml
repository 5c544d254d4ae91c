# Route planner settings (seed sections 2.3-2.5; docs/route.md). SI units: m, deg.
# R and D_max come from the robot file (config/robot.yaml): body.radius and H / sin(phi).
raster:
  resolution: 0.05          # m, grid cell; V-area borders are exact to resolution / sqrt(2)
  min_v_region_area: 0.02   # m^2: smaller V-region slivers (ragged raster borders) merge into
                            # the neighbour they share the longest border with
  max_cells: 4000000        # raster cells at most (about 60 bytes each): a map whose walls span
                            # more is refused with the figure instead of running out of memory
regions:                    # typing rules of section 2.3
  long_wall_factor: 1.0     # a "long straight wall" is at least this many D_max long
  parallel_tolerance_deg: 10.0   # two long walls this close to parallel, facing: 1F
  door_gap: 1.5             # m: a gap narrower than this between collinear wall pieces is a door
                            # (the wall stays one long wall; the door is a landmark). Doors are
                            # 0.8-1.2 m, corridors at least 1.8 m (docs/route.md)
  visibility: true          # a wall counts for a point only if the point sees part of it within
                            # D_max (false: every wall within D_max, seen or not)
search:                     # conduit search over V-regions, the five rules of section 2.5.1
  weight_1f: 1.0            # rule 3: cost per metre in a 1F region ...
  weight_2f: 1.0            # ... and in a 2F region (wall following covers distance cheaply)
  weight_3f: 1.3            # per metre in a 3F region (crowded, needs care)
  weight_0f: 20.0           # rule 4: per metre in a 0F region (only used when nothing else works)
  unoriented: 2.0           # rule 1: extra per metre travelled before any 2F/3F region
  region_change: 1.0        # rule 2: per region entered (fewest regions)
  v_region_change: 0.25     # per V-region entered
  wall_change: 2.0          # per change of V-area (the wall the robot keeps track of)
  end_not_3f: 0.5           # rule 5: per metre between the last 3F region and the goal
  narrow_width: 0.5         # m: a V-region narrower than this is hard to stay in (drift) ...
  narrow_weight: 3.0        # ... and costs this much extra per metre
  narrow_portal: 2.5        # crossing a border shorter than narrow_width (a sliver between two
                            # V-regions the route would have to thread) costs this much
  heuristic_weight: 1.0     # A* heuristic: straight-line distance x cheapest rate x this
                            # (1: exact; more: faster, weighted A*, routes may cost more)
  max_expansions: 200000    # search labels popped before giving up
route:
  min_run: 0.3              # m: shorter type/V-area runs merge into their neighbour
  turn_deg: 30.0            # heading change that counts as a turn (opening or corner)
  opening_depth: 0.5        # m: a side reading this much beyond the wall is an opening
  look_ahead_factor: 2.0    # D_max multiples scanned past a segment's end for its landmark
  sample_step: 0.1          # m between side scans along a segment
