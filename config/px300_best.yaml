# The best controller of docs/control.md on px300: the adaptive law with the hysteresis
# feedforward and the learning, every number from px300_demo.yaml. Load it after that file:
#   --ros-args --params-file config/px300_demo.yaml --params-file config/px300_best.yaml
# (px300_demo.yaml itself starts plain PI: the demo and the ROS tests switch from there.)

/**/controller:
  ros__parameters:
    mode: adaptive
    feedforward: hysteresis
    learning: repetitive
