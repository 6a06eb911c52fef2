# Test data: acceleration and jerk limits for scara-lift.urdf in the shape of a
# ros2_control / MoveIt joint_limits.yaml (made-up numbers, like the arm). The wrist has
# none, so it keeps basplan's defaults and the robot warns.
default_velocity_scaling_factor: 0.1
default_acceleration_scaling_factor: 0.1
joint_limits:
  lift:
    has_velocity_limits: true
    max_velocity: 0.3
    has_acceleration_limits: true
    max_acceleration: 0.8
    has_jerk_limits: true
    max_jerk: 40.0
    has_effort_limits: false
    max_effort: 0.0
  shoulder:
    has_acceleration_limits: true
    max_acceleration: 4.0
    has_deceleration_limits: true
    max_deceleration: 3.0
    has_jerk_limits: true
    max_jerk: 400.0
  elbow:
    has_velocity_limits: true
    max_velocity: 1.5
    has_acceleration_limits: true
    max_acceleration: 6.0
    has_jerk_limits: true
    max_jerk: 600.0
  wrist:
    has_acceleration_limits: false
    max_acceleration: 0.0
