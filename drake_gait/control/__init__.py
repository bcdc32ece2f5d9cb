"""The locomotion stack beyond the paper, as pure functions over a robot spec (:mod:`drake_gait.robots`):
leg kinematics (:mod:`.kinematics`) and the retargeting step (:mod:`.retarget`)."""
