# The standard fault mix for campaigns: every trial draws ONE entry (seeded by its seed), so a
# trial replays alone with `adl-exec run TASK --seed S --faults faults/standard.yaml`.
# Each entry: fault TYPE, a trigger `at:` ({call: N} | {probability: P} | {sim_time: T}),
# `times:` (how often it may fire), `weight:` (how often it is drawn) and type parameters.
# `adl-exec validate faults/standard.yaml` checks it (positioned errors).
pick: one
faults:
  - fault: none                      # fault-free trials, the baseline
    weight: 2
  # --- perception
  - fault: perception.nothing_found
    at: {call: 1}
  - fault: perception.offset         # a wrong pose: 3 cm off along the door
    at: {call: 1}
    offset: [0.0, 0.03, 0.0]
  - fault: perception.noise
    at: {call: 1}
    sigma: 0.01
  - fault: perception.false_positive
    at: {call: 1}
  # --- planning
  - fault: planning.failure
    at: {probability: 0.3}
    times: 2
  - fault: planning.timeout
    at: {call: 1}
    seconds: 2.0
  # --- execution
  - fault: execution.tracking_error
    at: {call: 1}
  - fault: execution.collision       # an obstacle appears in the path of the first free motion
    at: {call: 1}
  - fault: execution.collision       # the elbow is pushed during the turn
    at: {call: 1}
    mode: push
    kind: turn
  - fault: execution.slip
    at: {call: 1}
  - fault: execution.gripper_no_close
    at: {call: 1}
  - fault: execution.stall
    at: {call: 1}
  # --- sensors
  - fault: sensor.camera_dropout
    at: {call: 1}
    frames: 2
  # --- the user
  - fault: user.stop                 # during the approach
    at: {sim_time: 2.0}
  - fault: user.stop                 # while turning the handle
    at: {sim_time: 6.0}
  - fault: user.pause                # pause mid-motion, resume 2 s later
    at: {sim_time: 2.5}
    resume_after: 2.0
  # --- misbehaving skills
  - fault: skill.raise
    skill: detect_handle
    at: {call: 1}
  - fault: skill.hang
    skill: isGraspPossible
    at: {call: 1}
