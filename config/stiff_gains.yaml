# A stiffer PID set for the MuJoCo joints than the paper's kp 50 / ki 0.01 / kd 1.0, for better
# posture and support-pattern tracking. Overrides only the sim's gains; load it after hexapod.yaml:
#   ros2 launch hexapod_ros hexapod.launch.py gains_file:=<share>/config/stiff_gains.yaml
#   hexapod_bringup --gains-file stiff_gains.yaml
# kd 3: the torque is held for a whole 3.3 ms control period, so derivative feedback is stable
# only while kd < ~2 x (joint inertia + armature) x 300 Hz; kd 6 makes the tibias chatter, and
# kd 4 lets a loaded femur fall into a +-30 N m limit cycle (seen in the roll presets).

mujoco_sim:
  ros__parameters:
    kp: 400.0
    ki: 50.0
    kd: 3.0
