# A1 joints as DC motors (leggedrl/envs/actuators/drives.py DCMotor; docs/randomization.md):
#   python -m leggedrl.train robot=a1 +robot/actuator=a1_dc_motor
# Isaac Lab's values for the A1 (its UNITREE_A1_CFG): 33.5 N m stall torque, 21 rad/s no-load speed; the
# robot's kp/kd (robot.stiffness, robot.damping) and the MJCF torque limits (20 / 55 / 55 N m) stay.
_target_: leggedrl.envs.actuators.DCMotor
saturation_torque: 33.5     # [N m] at zero speed
velocity_limit: 21.0        # [rad/s] where the torque in the direction of motion reaches zero
torque_limit: null          # [N m] null: each joint's actuatorfrcrange
