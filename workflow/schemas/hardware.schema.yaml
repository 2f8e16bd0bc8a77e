$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  Hardware stage: pool logs (real, or written by the emulated pool twin), their merge
  into episode logs, and the matched simulation-hardware pairs of Table IV.
type: object
additionalProperties: false
properties:
  enabled:
    type: boolean
    default: true
    description: build the hardware stage's targets in `rule all`
  logs_dir:
    type: [string, "null"]
    default: null
    description: >-
      folder of real pool logs (resources/hardware/README.md), used as they are;
      null runs the emulated pool twin, whose results are labelled "emulated hardware (pool twin)"
  planner:
    type: [string, "null"]
    default: null
    description: name of the `sim.planners` entry (null = the first, the default planner) that plans on both platforms
  turbidity:
    type: string
    default: clear
    description: water of the pool trials (a name of coralplan.world.optics.TURBIDITY), both platforms
  lighting:
    type: string
    default: ambient
    description: the pool's controlled lighting (a name of coralplan.world.optics.LIGHTING), both platforms
  pairs:
    type: object
    additionalProperties: false
    default: {}
    description: the paired design (targets x reference primitives x repetitions)
    properties:
      targets:
        type: array
        items: {type: string, enum: [T1, T2, T3, T4]}
        minItems: 1
        uniqueItems: true
        default: [T1, T2, T3, T4]
        description: pool targets in the design
      primitives:
        type: array
        items: {type: string, enum: [orbit, patch, survey]}
        minItems: 1
        uniqueItems: true
        default: [orbit, patch, survey]
        description: reference primitives in the design
      repetitions:
        type: integer
        minimum: 1
        default: 3
        description: repetitions per target and primitive (each its own initial layout)
      seed:
        type: integer
        default: 7
        description: base seed of the layouts and of the twin's perturbations (pair k uses seed*1000+k)
  sync:
    type: object
    additionalProperties: false
    default: {}
    description: camera-mocap time synchronisation of the merge
    properties:
      tolerance_s:
        type: number
        exclusiveMinimum: 0
        default: 0.010
        description: largest |t_frame + offset - t_mocap| accepted by merge_asof (nearest)
      max_spread_s:
        type: number
        exclusiveMinimum: 0
        default: 0.005
        description: sync events disagreeing by more than this make the offset unidentifiable (error)
  merge:
    type: object
    additionalProperties: false
    default: {}
    description: what a recording must hold to be merged (else the merge stops, naming it)
    properties:
      min_stream_coverage:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.9
        description: least fraction of the frames' time span each mocap stream (vehicle, target) must span
      min_valid_fraction:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.5
        description: least fraction of post-transient frames that must be valid (synchronised, not corrupt)
  bag:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      topic map of recordings that are ROS 2 bags (resources/hardware/README.md); a
      `<rigid_body>` in a pose topic is replaced by episode.json's rigid-body name
    properties:
      topics:
        type: object
        additionalProperties: false
        default: {}
        properties:
          camera: {type: string, default: /camera/image_raw/compressed, description: "camera frames, sensor_msgs/msg/Image or CompressedImage (one message per frame; header.stamp = vehicle clock)"}
          camera_info: {type: string, default: /camera/camera_info, description: "sensor_msgs/msg/CameraInfo: image size, K, distortion (plumb_bob or rational_polynomial)"}
          tf_static: {type: string, default: /tf_static, description: "tf2_msgs/msg/TFMessage holding vehicle_frame -> the CameraInfo frame_id (camera to vehicle extrinsics)"}
          vehicle_pose: {type: string, default: "/mocap/<rigid_body>/pose", description: "geometry_msgs/msg/PoseStamped of the vehicle rigid body (mocap clock and axes)"}
          target_pose: {type: string, default: "/mocap/<rigid_body>/pose", description: "geometry_msgs/msg/PoseStamped of the target rigid body (mocap clock and axes)"}
          planner_output: {type: string, default: /coralplan/planner_output, description: "std_msgs/msg/String: the planner's raw output (exactly one message)"}
          sync: {type: string, default: /sync/strobe, description: "sensor_msgs/msg/TimeReference clock-sync events: header.stamp = vehicle clock, time_ref = mocap clock"}
      vehicle_frame:
        type: string
        default: base_link
        description: tf frame of the vehicle body (x forward, y left, z up), parent of the camera's optical frame
  twin:
    type: object
    additionalProperties: false
    default: {}
    description: the emulated pool twin (used when logs_dir is null)
    properties:
      format:
        type: string
        enum: [folder, bag]
        default: folder
        description: what the twin writes per pair, a log folder or a ROS 2 bag (same recording, same merged episode log)
      bag_storage:
        type: string
        enum: [mcap, sqlite3]
        default: mcap
        description: rosbag2 storage plugin of the twin's bags (format bag)
      mocap_rate_hz:
        type: number
        exclusiveMinimum: 0
        default: 100.0
        description: emulated motion-capture rate
      mass_rel_sd: {type: number, minimum: 0, default: 0.01, description: relative s.d. of the vehicle mass error against its nominal buoyancy trim}
      drag_rel_sd: {type: number, minimum: 0, default: 0.15, description: relative s.d. of the hull drag error}
      thruster_gain_sd: {type: number, minimum: 0, default: 0.05, description: s.d. of per-thruster gain errors}
      latency_s:
        type: array
        items: {type: number, minimum: 0}
        minItems: 2
        maxItems: 2
        default: [0.02, 0.08]
        description: range of the actuation latency (thrust commands delayed)
      current_mps:
        type: number
        minimum: 0
        default: 0.03
        description: largest horizontal water current speed (random direction)
      mocap_pos_sd_m: {type: number, minimum: 0, default: 0.0005, description: mocap position noise s.d.}
      mocap_rot_sd_deg: {type: number, minimum: 0, default: 0.15, description: mocap rotation noise s.d.}
      mocap_dropout_per_s:
        type: number
        minimum: 0
        default: 0.1
        description: rate of occlusion bursts per rigid body (blank cells)
      mocap_dropout_s:
        type: array
        items: {type: number, minimum: 0}
        minItems: 2
        maxItems: 2
        default: [0.02, 0.3]
        description: range of the length of one occlusion burst
      clock_offset_s:
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
        default: [-0.5, 0.5]
        description: range of the camera-to-mocap clock offset (estimated back from sync events)
      frame_jitter_s: {type: number, minimum: 0, default: 0.002, description: s.d. of camera timestamp jitter}
      corrupt_frame_rate: {type: number, minimum: 0, maximum: 1, default: 0.01, description: probability a frame is corrupt}
      distortion_k1:
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
        default: [-0.12, -0.04]
        description: range of the true radial distortion k1 (k2 = -k1/4); the image and masks are distorted with it
      calib_rel_sd: {type: number, minimum: 0, default: 0.005, description: relative s.d. of the calibration error of fx, fy and k1}
      mask_edge_flip: {type: number, minimum: 0, maximum: 1, default: 0.1, description: probability that a verified-mask edge pixel (4-neighbour of the other value) is flipped (annotation noise)}
