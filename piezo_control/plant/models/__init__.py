"""The stage models' equations, one module each: LuGre friction and the equation of motion
(:mod:`.lugre`), Bouc-Wen and Prandtl-Ishlinskii hysteresis driving one mode
(:mod:`.bouc_wen`, :mod:`.prandtl_ishlinskii`, :mod:`.mechanics`), creep (:mod:`.creep`), and
the family behind one compiled entry (:mod:`.family`).
"""
