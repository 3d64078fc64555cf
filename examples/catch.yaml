# catch.yaml — a fixed-base arm catches a ball thrown toward it (docs/planner.md).
#
# Units: SI (m, kg, s, rad).  W: floor frame, z up, the robot at the origin, the ball thrown from
# +x toward the robot.  Schema: as in capture.yaml (every field validated on load).
name: catch

robot:
  urdf: robots/servicer_iiwa.urdf   # the same iiwa-like arm, here on a fixed pedestal
  gripper:
    link: gripper
    xyz: [0, 0, 0.15]                 # tool point 0.15 m beyond the flange (the catching cup's centre)

base:
  type: fixed
  pose: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  mount: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}   # on a 0.5 m pedestal: shoulder (joint 2) at 0.86 m
  shapes:
    - {name: pedestal, type: box, size: [0.3, 0.3, 0.5], xyz: [0, 0, 0.25]}
    - {name: floor, type: box, size: [4.0, 4.0, 0.1], xyz: [0, 0, -0.05]}

target:
  name: ball
  # A softball-sized ball: r = 0.05 m, 0.18 kg; uniform solid sphere I = 2/5 m r^2 = 1.8e-4 kg m^2.
  mass: 0.18
  inertia: {ixx: 1.8e-4, iyy: 1.8e-4, izz: 1.8e-4}
  shapes:
    - {name: ball, type: sphere, radius: 0.05}
  grasp:
    # Grasp frame = the ball's centre.  z along +x of W (toward where the ball comes from): the
    # cup faces the incoming ball.  The ball does not spin, so this frame keeps its attitude.
    xyz: [0, 0, 0]
    rpy: [0, 1.5707963267948966, 0]
    feature: ball
  motion:
    type: ballistic
    gravity: [0, 0, -9.81]
  initial_state:
    # Tossed up from 0.95 m in front of the robot, 0.25 m above the floor, at (-0.6, 0, 4.7) m/s:
    # apex 1.38 m at t = 0.48 s, 0.66 m in front of the robot and 0.84 m from the shoulder
    # (reach 1.10 m).  A catch is a velocity match, and from rest, within the iiwa's joint speed
    # limits (joint 4: 75 deg/s), the tool point reaches ~1 m/s in half a second; so the ball is
    # caught around its apex, where it is slowest (0.6 m/s; 1.2 m/s at +-0.1 s).  It reaches the
    # floor at t = 1.01 s.
    position: [0.95, 0, 0.25]
    velocity: [-0.6, 0, 4.7]

# 3 axes x 3 points = 27 cells: lateral offset +-0.15 m, approach speed 0.4-0.8 m/s, vertical
# launch speed 4.5-4.9 m/s (apex 1.28-1.47 m at 0.46-0.50 s).  Higher balls need joint 4 faster
# than its limit from this ready pose; the planner (cold starts, 4 per cell) converged in 20 of
# the 27 cells when this file was written, the misses being low (vz 4.5) or fast-lateral corners.
task_space:
  - {param: y, lo: -0.15, hi: 0.15, n: 3}
  - {param: vx, lo: -0.8, hi: -0.4, n: 3}
  - {param: vz, lo: 4.5, hi: 4.9, n: 3}

collision:
  safety_margin: 0.01      # 1 cm: a catch is a fast (< 1 s) motion sampled at 30 via points
  pairs:
    - {a: [iiwa_link_3, iiwa_link_4, iiwa_link_5, iiwa_link_6, iiwa_link_7, gripper], b: target}
    - {a: [iiwa_link_2, iiwa_link_3, iiwa_link_4, iiwa_link_5, iiwa_link_6, iiwa_link_7, gripper], b: base}
    - {a: [iiwa_link_0, iiwa_link_1], b: [iiwa_link_4, iiwa_link_5, iiwa_link_6, iiwa_link_7, gripper]}
    - {a: iiwa_link_2, b: [iiwa_link_5, iiwa_link_6, iiwa_link_7, gripper]}
    - {a: iiwa_link_3, b: [iiwa_link_6, iiwa_link_7, gripper]}
    - {a: iiwa_link_4, b: [iiwa_link_7, gripper]}
  exemptions:
    # The ball enters the gripper's cup at the end.
    - {a: gripper, b: target/ball, after: 0.8}

problem:
  # Ready pose [rad]: tool point at (0.50, 0, 1.45) m facing +x, 0.16 m short of and 0.07 m
  # above the nominal apex; closest pair 0.18 m.
  q0: [0.0, -0.31, 0.0, -1.39, 0.0, 0.49, 0.0]
  via_points: 30
  control_points: 5
  # The ball is within reach from ~0.2 s on; by 0.9 s it has fallen to 0.5 m (floor at 1.01 s).
  T_min: 0.3
  T_max: 0.9
  tolerances:
    position: 0.01         # m: a 5 cm-radius ball in a cup
    orientation: 0.5       # rad: a ball has no preferred grasp orientation; only the cup must face it
    velocity: 0.05         # m/s: relative speed the cup absorbs
  weights:
    joint_acceleration: 1.0

solver:
  max_evaluations: 300
  ftol_rel: 1.0e-6
  xtol_rel: 1.0e-6
  starts: 4
