# PI with three times the demo's gains behind a notch at the stage's mode (docs/control.md,
# "Why the demo's values"). Load it after the demo file:
#   --ros-args --params-file config/px300_demo.yaml --params-file config/px300_pi_notch.yaml

/**/controller:
  ros__parameters:
    mode: pi
    feedforward: none
    learning: none
    kp: 37503.0            # [V/m] 3 x the demo's 12501: allowed with the mode notched out
    ki: 1.2501e+7          # [V/(m s)] 3 x the demo's 4.167e+6
    notch_frequency: 160.0 # [Hz] below the mode (168 Hz on px300, 150-190 Hz perturbed)
    notch_quality: 0.7     # wide enough for every perturbed stage's mode
