# The best controller of docs/control.md on px300 (offline): the adaptive law with k2 and
# velocity_cutoff raised, the hysteresis feedforward and the learning; every other number is
# px300_demo.yaml's. Load it after that file:
#   --ros-args --params-file config/px300_demo.yaml --params-file config/px300_best.yaml
# px300_demo.yaml itself starts plain PI with the adaptive law's earlier gains: the demo and
# the ROS tests switch from there, and in real time on a loaded machine these gains and the
# learning lost more than they gained (docs/control.md, "Real time").

/**/controller:
  ros__parameters:
    mode: adaptive
    # k2 200 (the sweep's 100 doubled) damps the 128-170 Hz mode a 10 ms square edge excites.
    k2: 200.0
    # [Hz] At 100 Hz the velocity filter and the loop's 1.5 samples of delay leave the 170 Hz
    # mode almost undamped: about 210 nm of the +/-50 um sine's error rang at 140-190 Hz and
    # did not repeat, which no learning removes; at 400 Hz 36 nm of it is left.
    velocity_cutoff: 400.0
    feedforward: hysteresis
    learning: repetitive
