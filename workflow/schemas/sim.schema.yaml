$schema: "https://json-schema.org/draft/2020-12/schema"
description: The MuJoCo pool, the shared motion interface (mapper), the controller and the factorial episode suite.
type: object
additionalProperties: false
definitions:
  vec3: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
  names: {type: array, items: {type: string}, uniqueItems: true}
properties:
  seed: {type: integer, default: 7, description: seed of the per-episode start-pose jitter and of the unlabelled recordings' conditions}
  timestep_s: {type: number, exclusiveMinimum: 0, default: 0.005, description: physics time step (s)}
  control_hz: {type: number, exclusiveMinimum: 0, default: 50, description: waypoint-controller rate (Hz); a multiple of the physics rate is used}
  pool:
    type: object
    additionalProperties: false
    default: {}
    description: pool workspace (floor z = 0, origin at the pool centre)
    properties:
      length_m: {type: number, exclusiveMinimum: 0, default: 10.0, description: inner length along x (m)}
      width_m: {type: number, exclusiveMinimum: 0, default: 6.0, description: inner width along y (m)}
      depth_m: {type: number, exclusiveMinimum: 0, default: 2.0, description: water depth (m)}
      wall_thickness_m: {type: number, exclusiveMinimum: 0, default: 0.2, description: wall thickness (m)}
      overhead_light: {type: number, minimum: 0, maximum: 1, default: 0.3, description: diffuse intensity of the fixed overhead pool light}
  layout:
    type: object
    additionalProperties: false
    default: {}
    description: initial layout of the targets (shared with the paired hardware episodes)
    properties:
      id: {type: string, default: pool-b, description: layout identifier written into every episode log}
      rationale: {type: string, default: "deck-side row in a 10 x 6 m pool (config/config.yaml explains the placement)", description: "why the targets sit where they do (free text, written into the scene file)"}
      targets:
        type: object
        description: "target id (a key of corals.POOL_TARGETS) -> [x, y, yaw_deg] on the floor; colonies collide with the vehicle (convex hull of each colony mesh)"
        additionalProperties: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
        default: {T1: [-2.6, -2.0, 15.0], T2: [-0.7, -1.4, -40.0], T3: [1.2, -1.7, 70.0], T4: [3.0, -0.8, 135.0]}
  vehicle:
    type: object
    additionalProperties: false
    default: {}
    description: the BlueROV2 Heavy plant (von Benzon et al. 2022; sources in docs/vehicle_model.md)
    properties:
      mass_kg: {type: number, exclusiveMinimum: 0, default: 13.5, description: "rigid-body mass (kg; von Benzon et al. 2022, Heavy)"}
      inertia_kgm2: {$ref: "#/definitions/vec3", default: [0.26, 0.23, 0.37], description: "rigid-body inertia Ix, Iy, Iz about the centre of mass (kg m^2; von Benzon et al. 2022)"}
      added_mass: {type: array, items: {type: number, minimum: 0}, minItems: 6, maxItems: 6, default: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222], description: "added mass surge, sway, heave (kg) and roll, pitch, yaw (kg m^2), each along its body axis (tendon and ball-joint armature) with Fossen's added-mass Coriolis terms (von Benzon et al. 2022)"}
      damping_linear: {type: array, items: {type: number, minimum: 0}, minItems: 6, maxItems: 6, default: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0], description: "linear damping per body axis (N s/m; N m s for rotations; von Benzon et al. 2022)"}
      damping_quadratic: {type: array, items: {type: number, minimum: 0}, minItems: 6, maxItems: 6, default: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5], description: "quadratic damping per body axis (N s^2/m^2; N m s^2 for rotations; von Benzon et al. 2022)"}
      displaced_volume_m3: {type: number, exclusiveMinimum: 0, default: 0.0134, description: "displaced volume (m^3): buoyancy rho g V (von Benzon et al. 2022; slightly less than the weight)"}
      cob_above_com_m: {type: number, minimum: 0, default: 0.01, description: "centre of buoyancy above the centre of mass (m; von Benzon et al. 2022): restoring roll/pitch"}
      size_m: {$ref: "#/definitions/vec3", default: [0.457, 0.575, 0.254], description: "hull box length, width, height (m): the BlueROV2 Heavy frame (Blue Robotics: 457 x 575 x 254 mm); collision and rendering shape, thruster placement and the mapper's vehicle radius (half-diagonal, 0.39 m)"}
      supply_voltage_v: {type: number, exclusiveMinimum: 0, default: 12.0, description: "thruster supply voltage (V): selects the T200 thrust table (only the Blue Robotics 12 V table is implemented)"}
      thruster_tau_s: {type: number, exclusiveMinimum: 0, default: 0.076, description: "first-order thruster lag (s): the dominant pole (13.2 rad/s) of von Benzon et al.'s third-order T200 model"}
      lamp_cutoff_deg: {type: number, exclusiveMinimum: 0, maximum: 90, default: 40.0, description: half-angle of the two forward lamps}
  current:
    type: object
    additionalProperties: false
    default: {}
    description: "horizontal water current: mean + first-order Gauss-Markov per axis, seeded per episode (v <- (1 - dt mu) v + noise_amp U(-1/2, 1/2), clamped)"
    properties:
      mean_mps: {$ref: "#/definitions/vec3", default: [0.0, 0.0, 0.0], description: "mean current (m/s, world; an indoor pool: none)"}
      mu_per_s: {type: number, minimum: 0, default: 0.05, description: "Gauss-Markov decay rate (1/s; ASSUMPTION)"}
      noise_amp_mps: {type: number, minimum: 0, default: 0.002, description: "Gauss-Markov noise amplitude per control tick (m/s; ASSUMPTION: pool circulation of about 1 cm/s)"}
      limit_mps: {type: number, minimum: 0, default: 0.03, description: "clamp of the fluctuation per axis (m/s; 3 cm/s pool circulation, shared/notes)"}
  tether:
    type: object
    additionalProperties: false
    default: {}
    description: "the vehicle's hand-tended tether (coralplan.sim.vehicle.Tether): a straight line from the deck anchor to an attachment point off the centre of mass, the tender's pull, a stop at the paid-out length, drag growing with that length, snags on colonies"
    properties:
      enabled: {type: boolean, default: true, description: apply the tether wrench}
      anchor_m: {$ref: "#/definitions/vec3", default: [0.0, -3.0, 2.0], description: "deck anchor of the tether (m, world): the top of the deck wall (y = -3 m) at the surface, where the layout puts operators"}
      length_m: {type: number, exclusiveMinimum: 0, default: 6.5, description: "paid-out length (m; ASSUMPTION: reaches every point of the motion-capture volume, at most 6.34 m from the anchor, with slack to spare); no longer than the pool's diagonal"}
      attachment_m: {$ref: "#/definitions/vec3", default: [-0.2, 0.0, 0.05], description: "where the tether leaves the vehicle, body frame (m; ASSUMPTION: the penetrator on the aft end cap of the electronics tube, above the centre of mass)"}
      stop_stiffness_n_per_m: {type: number, minimum: 0, default: 2000.0, description: "stiffness of the stop once the path is longer than the paid-out length (N/m; ASSUMPTION: the stiffest spring the 5 ms explicit step integrates accurately on the vehicle, softer than the cable itself)"}
      diameter_m: {type: number, exclusiveMinimum: 0, default: 0.0076, description: "cable diameter (m; Blue Robotics Fathom ROV tether, 7.6 mm)"}
      drag_coefficient: {type: number, minimum: 0, default: 2.0, description: "cross-flow drag coefficient of the cable (Blue Robotics forum figure)"}
      pull_n: {type: number, minimum: 0, default: 1.0, description: "the tender's constant pull along the line (N): an ASSUMPTION (no published figure); benchmarks/sim.py --tether-sweep shows its effect"}
  navigation:
    type: object
    additionalProperties: false
    default: {}
    description: "what the controller acts on: pool motion capture (rate, latency, noise, pose-dependent occlusion of the marker tree, random dropouts, hold-last) and the gyro; coralplan.sim.navigation, shared with the twin"
    properties:
      rate_hz: {type: number, exclusiveMinimum: 0, default: 100.0, description: motion-capture sample rate (Hz)}
      latency_s: {type: number, minimum: 0, default: 0.03, description: "delay from a capture to the controller (s; ASSUMPTION: capture, network and middleware)"}
      pos_sd_m: {type: number, minimum: 0, default: 0.0005, description: "position noise s.d. (m; tank mocap errors are under 3 mm, arXiv 2305.04226)"}
      rot_sd_deg: {type: number, minimum: 0, default: 0.15, description: "rotation noise s.d. (deg; under 0.3 deg, arXiv 2305.04226)"}
      cameras_m:
        type: array
        items: {$ref: "#/definitions/vec3"}
        minItems: 2
        default: [[-4.9, -2.9, 1.8], [0.0, -2.9, 1.8], [4.9, -2.9, 1.8], [4.9, 0.0, 1.8], [4.9, 2.9, 1.8], [0.0, 2.9, 1.8], [-4.9, 2.9, 1.8], [-4.9, 0.0, 1.8]]
        description: "motion-capture camera positions (m, world; ASSUMPTION: eight underwater cameras on the walls 0.2 m below the surface, at the corners and the middle of each wall, the usual ring of a tank installation)"
      marker_tree_m:
        type: array
        items: {$ref: "#/definitions/vec3"}
        minItems: 3
        default: [[0.10, 0.0, 0.25], [-0.05, 0.10, 0.28], [-0.12, -0.06, 0.25], [0.0, -0.08, 0.32]]
        description: "the vehicle's markers (m, body frame; ASSUMPTION: an asymmetric four-marker tree on a mast 0.12-0.2 m above the frame's top)"
      marker_cone_deg: {type: number, exclusiveMinimum: 0, maximum: 180, default: 110.0, description: "a camera sees a marker only within this angle of the tree's up axis (deg; ASSUMPTION from the geometry: the lowest marker 0.12 m above the frame's top, whose half-width is 0.29 m, so the frame hides what lies more than atan(0.12 / 0.29) = 22 deg below the horizontal)"}
      min_cameras_per_marker: {type: integer, minimum: 2, default: 2, description: "cameras that must see a marker to triangulate it (two views, the minimum)"}
      min_markers: {type: integer, minimum: 3, default: 3, description: "triangulated markers the rigid body needs (three non-collinear markers fix a pose); at most the tree's markers"}
      dropout_per_s: {type: number, minimum: 0, default: 0.1, description: "rate of random occlusion bursts beside the pose-dependent occlusion (1/s; ASSUMPTION: bubbles, reflections and marker swaps that the geometry does not model)"}
      dropout_s: {type: array, items: {type: number, minimum: 0}, minItems: 2, maxItems: 2, default: [0.02, 0.3], description: "range of the length of one random occlusion burst (s; ASSUMPTION); the estimate holds the last sample"}
      velocity_filter: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.2, description: "EMA weight of a new mocap velocity difference (at 100 Hz about 45 ms)"}
      gyro_sd_rad_s: {type: number, minimum: 0, default: 0.00123, description: "angular-velocity noise s.d. of the body-rate sensor (rad/s; HoloOcean IMU default)"}
  mission:
    type: object
    additionalProperties: false
    default: {}
    description: "the mission runner: progress-driven references, waypoint acceptance and per-segment time budgets"
    properties:
      tracking_tolerance_m: {type: number, exclusiveMinimum: 0, default: 0.10, description: "the path parameter advances only while the navigation estimate is this close to the reference (m; ASSUMPTION: twice the acceptance radius)"}
      acceptance_radius_m: {type: number, exclusiveMinimum: 0, default: 0.05, description: "a segment's end waypoint is reached within this distance of the vehicle centre (m; ASSUMPTION: the paper's main patch tolerance)"}
      heading_tolerance_deg: {type: number, exclusiveMinimum: 0, default: 10.0, description: "and within this heading error (deg; ASSUMPTION)"}
      budget_factor: {type: number, exclusiveMinimum: 0, default: 2.0, description: "each segment's time budget is budget_factor x its shaped nominal duration + budget_margin_s (ASSUMPTION: a vehicle that keeps half the commanded pace on average still completes)"}
      budget_margin_s: {type: number, minimum: 0, default: 5.0, description: "added to every segment's budget (s; ASSUMPTION: settling within the acceptance radius at the segment's end, about twice the nominal loop's 2 % settling time)"}
  camera:
    type: object
    additionalProperties: false
    default: {}
    description: forward camera of the vehicle
    properties:
      width: {type: integer, minimum: 16, default: 160, description: image width (px)}
      height: {type: integer, minimum: 16, default: 120, description: image height (px)}
      fovy_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180, default: 64.0, description: vertical field of view (80 deg horizontal at 4:3)}
      rate_hz: {type: number, exclusiveMinimum: 0, default: 5.0, description: logged frame rate (Hz)}
      pos_m: {$ref: "#/definitions/vec3", default: [0.235, 0.0, 0.0], description: "optical centre in the vehicle body frame (m): at the hull's front face"}
      tilt_deg: {type: number, minimum: -90, maximum: 90, default: 20.0, description: downward tilt of the optical axis (deg)}
      ref_supersample: {type: integer, minimum: 1, default: 4, description: "reference masks are filled at this factor of the resolution and reduced by majority, approximating the renderer's pixel-centre sampling"}
  turbidity: {$ref: "#/definitions/names", default: [clear, low, medium, high], description: turbidity levels of the suite (names of optics.TURBIDITY)}
  lighting: {$ref: "#/definitions/names", default: [ambient, headlight, lamps], description: lighting levels of the suite (names of optics.LIGHTING)}
  primitives: {$ref: "#/definitions/names", default: [orbit, patch, survey], description: reference primitives of the suite (supported vocab primitives)}
  targets: {$ref: "#/definitions/names", default: [T1, T2, T3, T4], description: targets of the suite (keys of layout.targets)}
  controller:
    type: object
    additionalProperties: false
    default: {}
    description: "waypoint controller: position PID with conditional integration and velocity, acceleration and drag feed-forward, attitude PD, pseudo-inverse thrust allocation, on the navigation estimate, with its own nominal model; gains by pole placement on that model (docs/vehicle_model.md)"
    properties:
      bandwidth_hz: {type: number, exclusiveMinimum: 0, default: 0.17, description: "-3 dB bandwidth of the position loop on the nominal mass (Hz): the controller bandwidth; natural frequency by Fossen's relation (docs/vehicle_model.md gives the design rule: 45 deg phase margin with the loop's lags)"}
      attitude_bandwidth_hz: {type: number, exclusiveMinimum: 0, default: 0.3, description: "-3 dB bandwidth of the roll/pitch/yaw PD on the nominal inertia (Hz)"}
      damping: {type: number, exclusiveMinimum: 0, default: 1.0, description: damping ratio of the position and attitude loops on the nominal model}
      integral_ratio: {type: number, exclusiveMinimum: 0, default: 4.0, description: "ki = (omega_n / integral_ratio) kp (Fossen's rule of thumb is 10; ArduSub's Sub defaults are equivalent to 3.7; docs/vehicle_model.md)"}
      integral_limit_n: {$ref: "#/definitions/vec3", default: [5.0, 5.0, 12.0], description: "bound of the integral force per world axis x, y, z (N): twice the largest modelled steady disturbance on the axis as commanded through the linear thrust map (docs/vehicle_model.md)"}
      integral_band_m: {type: number, exclusiveMinimum: 0, default: 0.10, description: "conditional integration: an axis integrates only while its position error is within this band (m; ASSUMPTION: the mission's tracking tolerance, beyond which the reference waits)"}
      reference:
        type: object
        additionalProperties: false
        default: {}
        description: "the shaped reference: each segment is flown rest to rest with a trapezoidal speed profile (accel_mps2), smoothed over accel_mps2 / jerk_mps3 seconds (the jerk limit)"
        properties:
          accel_mps2: {type: number, exclusiveMinimum: 0, default: 0.2, description: "acceleration limit of the reference (m/s^2; ASSUMPTION, docs/vehicle_model.md)"}
          jerk_mps3: {type: number, exclusiveMinimum: 0, default: 0.4, description: "jerk limit of the reference (m/s^3; ASSUMPTION, docs/vehicle_model.md)"}
      nominal:
        type: object
        additionalProperties: false
        default: {}
        description: the controller's own vehicle model (not the plant)
        properties:
          mass_kg: {type: number, exclusiveMinimum: 0, default: 13.5, description: "nominal rigid mass (kg): the weighed mass"}
          added_mass: {$ref: "#/definitions/vec3", default: [6.4, 7.1, 18.7], description: "nominal added mass surge, sway, heave (kg): von Benzon et al. (2022) rounded to two figures; x and y use the mean of surge and sway"}
          inertia_kgm2: {$ref: "#/definitions/vec3", default: [0.26, 0.23, 0.37], description: "nominal inertia (kg m^2): rigid, no added inertia"}
          drag_linear: {$ref: "#/definitions/vec3", default: [14.0, 0.0, 33.0], description: "linear drag feed-forward surge, sway, heave (N s/m): von Benzon et al. (2022) rounded to two figures"}
          drag_quadratic: {$ref: "#/definitions/vec3", default: [140.0, 220.0, 190.0], description: "quadratic drag feed-forward surge, sway, heave (N s^2/m^2): von Benzon et al. (2022) rounded to two figures"}
          net_weight_n: {type: number, default: 0.0, description: "weight minus buoyancy the controller compensates (N): trimmed neutral; the plant's residual is left to the integral"}
          thrust_deadband_cmd: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.1, description: "command offset that skips the thruster deadband (normalised; 40 us of 400 us)"}
          max_thrust_n: {type: array, items: {type: number}, minItems: 2, maxItems: 2, default: [-28.6, 36.4], description: "published T200 [reverse, forward] thrust at 12 V (N; 2.92 / 3.71 kgf): the linear thrust map's ends"}
  mapper:
    type: object
    additionalProperties: false
    default: {}
    description: the shared motion interface (coralplan.sim.mapper); all distances camera-to-target reference point unless stated
    properties:
      wall_margin_m: {type: number, minimum: 0, default: 0.54, description: closest allowed approach of the vehicle centre to a wall (m)}
      colony_clearance_m: {type: number, minimum: 0, default: 0.35, description: clearance between the vehicle hull sphere and another colony's bounding sphere (m)}
      orbit:
        type: object
        additionalProperties: false
        default: {}
        properties:
          standoff_m: {type: number, exclusiveMinimum: 0, default: 1.0, description: camera-to-target distance on the arc (m)}
          arc_deg: {type: number, exclusiveMinimum: 0, maximum: 360, default: 180.0, description: commanded azimuth sweep (deg)}
          speed_mps: {type: number, exclusiveMinimum: 0, default: 0.2, description: camera speed along the arc (m/s)}
          waypoint_step_deg: {type: number, exclusiveMinimum: 0, default: 5.0, description: azimuth spacing of the waypoints (deg)}
      patch:
        type: object
        additionalProperties: false
        default: {}
        properties:
          standoff_m: {type: number, exclusiveMinimum: 0, default: 0.30, description: camera-to-target hover distance (m)}
          hold_s: {type: number, exclusiveMinimum: 0, default: 10.0, description: hover duration (s)}
      survey:
        type: object
        additionalProperties: false
        default: {}
        properties:
          length_m: {type: number, exclusiveMinimum: 0, default: 4.4, description: transect length (m)}
          speed_mps: {type: number, exclusiveMinimum: 0, default: 0.3, description: transect speed (m/s)}
          lateral_offset_m: {type: number, minimum: 0, default: 0.9, description: horizontal offset of the transect line from the target (m)}
          height_m: {type: number, default: 0.6, description: camera height above the target reference point (m)}
          axis: {$ref: "#/definitions/vec3", default: [1.0, 0.0, 0.0], description: transect direction in the target frame (its horizontal part is used)}
          waypoint_step_m: {type: number, exclusiveMinimum: 0, default: 0.2, description: waypoint spacing (m)}
      approach_speed_mps: {type: number, exclusiveMinimum: 0, default: 0.25, description: speed from the start pose to the primitive's first waypoint (m/s)}
  episode:
    type: object
    additionalProperties: false
    default: {}
    properties:
      start_standoff_m: {type: number, exclusiveMinimum: 0, default: 1.0, description: "camera-to-target distance of the start pose (m); the start pose faces the target from the pool centre's side"}
      start_jitter_m: {type: number, minimum: 0, default: 0.05, description: s.d. of the seeded start-position perturbation (m)}
      start_jitter_deg: {type: number, minimum: 0, default: 5.0, description: s.d. of the seeded start-azimuth perturbation (deg)}
      idle_s: {type: number, exclusiveMinimum: 0, default: 8.0, description: station-keeping at the start pose logged for a non-executable plan (s)}
      transient_s: {type: number, minimum: 0, default: 1.0, description: frames in the first transient_s after the primitive's first waypoint is reached are not scored (post_transient false); approach frames are not scored either}
      tail_s: {type: number, minimum: 0, default: 1.0, description: hold at the last waypoint after the primitive is accepted there (s)}
  unlabelled:
    type: object
    additionalProperties: false
    default: {}
    properties:
      count: {type: integer, minimum: 0, default: 3, description: extra recordings outside the factorial design (no task label; excluded from analyses and listed)}
  task_texts: {type: string, default: resources/sim/task_texts.yaml, description: manifest task text per reference primitive (repository-relative)}
  planners:
    description: planners whose predictions are executed; the first is the default (Tables II and III); each gets its own Table II
    type: array
    minItems: 1
    default: [{name: coralplan_seed42, kind: adapter, setting: full, seed: 42}, {name: reference, kind: reference}]
    items:
      type: object
      additionalProperties: false
      required: [name, kind]
      properties:
        name: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: folder name under results/sim/}
        kind: {type: string, enum: [adapter, keyword, majority, reference], description: "planner kind (coralplan.planner.api.load_planner); reference executes each episode's manifest reference primitive (the executor-only cohort, coralplan.sim.plans)"}
        setting: {type: [string, "null"], default: null, description: "adapter setting (full, image_only, instruction_only, ...)"}
        seed: {type: [integer, "null"], default: null, description: adapter training seed}
  sensitivity:
    type: object
    additionalProperties: false
    default: {}
    description: extra rescoring outputs beside Table III (all on the frozen default-planner logs)
    properties:
      patch_min_fraction: {type: array, items: {type: number}, default: [0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0], description: grid of rho_p (others at the main setting)}
      patch_tolerance_m: {type: array, items: {type: number}, default: [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08], description: grid of epsilon_p (m)}
      survey_min_span_m: {type: array, items: {type: number}, default: [3.0, 3.25, 3.5, 3.7, 3.8, 4.0, 4.2], description: grid of L_s (m)}
      orbit_min_span_deg: {type: array, items: {type: number}, default: [90, 105, 120, 135, 150, 165, 180], description: orbit-threshold sweep (deg)}
