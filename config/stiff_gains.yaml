# A stiffer PID set for the MuJoCo joints, for better posture tracking than the original's
# kp 50 / ki 0.01 / kd 1.0. Overrides only the sim's gains; load it after hexapod.yaml:
#   ros2 launch hexapod_ros hexapod.launch.py gains_file:=<share>/config/stiff_gains.yaml
#   hexapod_bringup --gains-file stiff_gains.yaml
# Values are provisional (to be tuned).

mujoco_sim:
  ros__parameters:
    kp: 400.0
    ki: 20.0
    kd: 6.0
