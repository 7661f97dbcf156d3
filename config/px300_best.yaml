# The best controller of docs/control.md on px300 (offline): the adaptive law with k2 and
# velocity_cutoff raised and slower adaptation, the hysteresis feedforward and the learning with
# its filter; every other number is px300_demo.yaml's. Load it after that file:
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
    # mode almost undamped: the +/-50 um sine's error rang at 140-190 Hz without repeating,
    # which no learning removes. 450 Hz leaves least of it with the learning filter below.
    velocity_cutoff: 450.0
    feedforward: hysteresis
    # [s] No lead: with the learning on, the feedforward one sample ahead left the square 100 nm
    # worse (it steps before the law's reference does at each edge).
    feedforward_lead: 0.0
    learning: repetitive
    # Learning filter eq. (L4) at the loop's resonance from the law's reference to the position
    # (its peak of 5-9 at 195-230 Hz on px300 and its +/-20 % stages): with it Q may pass the
    # learning up to 225 Hz, where the ringing after the square's 10 ms edges and the
    # triangle's corners lies (Q at 100 Hz left 532 nm on the square). Gain below 1: at 1 the
    # +/-20 % stages drifted up, where the mode has moved away from the filter's.
    learning_gain: 0.75
    learning_cutoff: 225.0        # [Hz]
    learning_filter_frequency: 200.0  # [Hz]
    learning_filter_damping: 0.18
    # Eq. (L5): while learning, the adaptation 5x slower than the demo's beta_0, beta_3: with
    # the learning passing up to 225 Hz the estimates, driven by z2 against the shaped
    # reference, wandered at a few Hz from period to period (an error no learning removes);
    # without theta3's adaptation at all the +/-20 % gain and stiffness stages diverged.
    learning_adaptation: 0.2
