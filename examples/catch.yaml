# catch.yaml — a fixed-base arm catches a ball thrown toward it (SPEC §3).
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
    # Thrown from 1.35 m in front of the robot, 0.30 m above the floor, at (-1.0, 0, 5.0) m/s:
    # apex 1.57 m at t = 0.51 s; at t = 0.6-0.75 s the ball is 0.75-0.9 m from the shoulder
    # (reach 1.10 m) and moves at 1.3-2.1 m/s; it reaches the floor at t = 1.07 s.
    position: [1.35, 0, 0.30]
    velocity: [-1.0, 0, 5.0]

# 3 axes x 3 points = 27 cells: lateral offset +-0.2 m, approach speed 0.8-1.2 m/s, vertical
# launch speed 4.6-5.4 m/s (apex 1.38-1.79 m).
task_space:
  - {param: y, lo: -0.2, hi: 0.2, n: 3}
  - {param: vx, lo: -1.2, hi: -0.8, n: 3}
  - {param: vz, lo: 4.6, hi: 5.4, n: 3}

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
  # Ready pose [rad]: tool point at (0.50, 0, 1.32) m, facing +x, ~0.2 m behind the nominal
  # ball's path at t = 0.65 s; closest pair 0.13 m.
  q0: [0.0, -0.42, 0.0, -1.81, 0.0, 0.18, 0.0]
  via_points: 30
  control_points: 5
  # Before 0.4 s the ball is out of reach (> 1.1 m from the shoulder); after 1.0 s it is at the floor.
  T_min: 0.4
  T_max: 1.0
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
