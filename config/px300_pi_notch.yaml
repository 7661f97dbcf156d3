# PI with its gains raised behind a notch at the stage's mode (issue 13, item 3). Load it after
# the demo file:
#   --ros-args --params-file config/px300_demo.yaml --params-file config/px300_pi_notch.yaml
# The demo's PI gains (kp 0.3 V/V) are what the 170 Hz mode allows without a notch: the loop
# gain there is close to 1 (docs/control.md). The notch takes the mode out of the loop, and
# three times those gains then give an 18 Hz closed-loop bandwidth (6 Hz without) with a peak
# sensitivity of 2.4 dB on px300, and hold on every stage model, each with +/-20 % of each
# quantity (offline, a 10 um 1-300 Hz sweep, a constant reference and piezo bench control).

/**/controller:
  ros__parameters:
    mode: pi
    feedforward: none
    learning: none
    kp: 37503.0         # [V/m] 3 x 12501
    ki: 1.2501e+7       # [V/(m s)] 3 x 4.167e+6
    # [Hz] below the mode (168 Hz on px300, 150-190 Hz on the perturbed stages), Q 0.7 wide
    # enough for all of them: at 170 Hz the Bouc-Wen stages with stiffness -20 % oscillated
    # (a constant reference), at Q 1 the peak sensitivity was 4.3 dB.
    notch_frequency: 160.0
    notch_quality: 0.7
