# PDDL-style actions for assistive manipulation, shared by all trees.
# Each action: symbolic preconditions (pre) -> computed checks that call skills and bind their
# outputs (checks) -> the body (run) -> effects verified by sensor skills (verify) -> effects.
domain: adl
predicates:
  Empty: {params: [gripper]}
  At: {params: [gripper, pose]}
  In: {params: [obj, gripper], sensor: graspHeld}
  Turned: {params: [handle], sensor: handleTurned}
  DoorOpen: {params: [door], sensor: doorOpened}
  ArmAt: {params: [pose], sensor: armAt}      # the arm is at a joint configuration (encoders)
  FoodOnSpoon: {params: [held], sensor: isFoodOnSpoon}   # seen by the camera
  Known: {params: [obj]}     # perception (or a skill) bound a value to it; for the planner
  Opened: {params: [part], sensor: partOpened}   # an articulated part, seen opened
  Closed: {params: [part], sensor: partClosed}   # seen back at its closed face
  BaseAt: {params: [base]}   # the mobile base stands at this planar pose (moveBase)
  Placed: {params: [obj, surface], sensor: objectPlaced}   # seen standing on the surface
actions:
  grasp:
    params: [obj, gripper, p1, p2, traj]
    pre: [Empty(gripper), At(gripper, p1)]
    checks: [isGraspPossible(p2, obj), isMotionPossible(traj, p1, p2)]
    run: [openGripper(gripper), execute(traj), closeGripper(gripper)]
    verify: [In(obj, gripper)]
    effects: [In(obj, gripper), not Empty(gripper), At(gripper, p2), not At(gripper, p1)]
  turn:
    params: [obj, gripper, p1, p2, traj, angle]
    pre: [In(obj, gripper), At(gripper, p1)]
    checks: [isTurnPossible(traj, p2, obj, p1, angle)]
    run: [execute(traj)]
    defaults: {angle: 45}      # deg, when a planner puts turn in a plan
    verify: [In(obj, gripper), Turned(obj)]
    effects: [Turned(obj), At(gripper, p2), not At(gripper, p1)]
  pull:
    params: [door, obj, gripper, p1, p2, traj, angle]
    pre: [In(obj, gripper), Turned(obj), At(gripper, p1)]
    checks: [isPullPossible(traj, p2, door, p1, angle)]
    run: [execute(traj)]
    defaults: {angle: 25}      # deg, when a planner puts pull in a plan
    verify: [In(obj, gripper), DoorOpen(door)]
    effects: [DoorOpen(door), At(gripper, p2), not At(gripper, p1)]
  returnHandle:
    params: [obj, gripper, p1, p2, traj]
    pre: [In(obj, gripper), Turned(obj), At(gripper, p1)]
    checks: [isReturnHandlePossible(traj, p2, p1)]
    run: [execute(traj)]
    verify: [In(obj, gripper)]
    effects: [not Turned(obj), At(gripper, p2), not At(gripper, p1)]
  release:
    params: [obj, gripper, p1, p2, traj]
    pre: [In(obj, gripper), At(gripper, p1)]
    checks: [isRetreatPossible(traj, p2, p1, 0.06)]
    run: [openGripper(gripper), execute(traj)]
    effects: [not In(obj, gripper), Empty(gripper), At(gripper, p2), not At(gripper, p1)]
  moveTo:
    params: [gripper, p1, p2, traj]
    pre: [Empty(gripper), At(gripper, p1)]
    checks: [isMotionPossible(traj, p1, p2)]
    run: [execute(traj)]
    effects: [At(gripper, p2), not At(gripper, p1)]
  driveBase:        # the wheelchair drives to a base pose (isBasePlacementPossible's), arm empty
    params: [gripper, base]
    pre: [Empty(gripper)]
    run: [moveBase(base)]
    effects: [BaseAt(base)]
  # --- self-feeding (thesis ch. 4, 5.2.2).  `held` is the spoon in the hand (its pose in the
  # hand, estimated at the grasp, rebound by refineHeldSpoon when the camera locates it);
  # `bowl` and `mouth` are what perception reported.  After the scoop the camera finds a view
  # of the scoop (lookAtScoop), the spoon is located in the hand (refineHeldSpoon), and the
  # sensor of FoodOnSpoon judges one frame from that view (it moves and changes nothing).
  grabFood:
    params: [spoon, held, gripper, p2, p3, traj, bowl]
    pre: [In(spoon, gripper), At(gripper, p2)]
    checks: [isScoopPossible(traj, p3, p2, held, bowl)]
    run: [execute(traj), lookAtScoop(held), refineHeldSpoon(held, held)]
    verify: [In(spoon, gripper), FoodOnSpoon(held)]
    effects: [FoodOnSpoon(held), At(gripper, p3), not At(gripper, p2)]
  feedUser:
    params: [spoon, held, gripper, p3, p4, traj, mouth]
    pre: [In(spoon, gripper), FoodOnSpoon(held), At(gripper, p3)]
    checks: [isFeedPossible(traj, p4, p3, held, mouth)]
    run: [execute(traj)]
    verify: [In(spoon, gripper)]
    effects: [At(gripper, p4), not At(gripper, p3)]
  traceBack:
    params: [spoon, held, gripper, p4, p2, p3, p5, traj, bowl, mouth]
    pre: [In(spoon, gripper), At(gripper, p4)]
    checks: [isTraceBackPossible(traj, p5, p4, p3, p2, held, bowl, mouth)]
    run: [execute(traj)]
    verify: [In(spoon, gripper)]
    effects: [not FoodOnSpoon(held), At(gripper, p2), not At(gripper, p4)]
  # --- perception and recovery, so a planner (a `plan:` node) can put them in a plan.  A
  # perception action names the objects it finds by its params and declares them Known.
  perceiveDoor:
    params: [handle, door]
    run: [detect_handle(handle, door), updatePlanningScene(door, handle)]
    effects: [Known(handle), Known(door)]
  perceiveMouth:
    params: [mouth]
    run: [lookAt('user'), detect_mouth(mouth)]
    effects: [Known(mouth)]
  perceiveSpoon:
    params: [spoon, bowl, mouth]
    pre: [Known(mouth)]
    run: [lookAt('table'), detect_spoon_in_bowl(spoon, bowl), updateFeedingScene(bowl, mouth),
          lookAt('scoop')]
    effects: [Known(spoon), Known(bowl)]
  holdSpoon:        # after a verified grasp: the spoon in the hand joins the planning scene
    params: [spoon, held, gripper, p]
    pre: [In(spoon, gripper), At(gripper, p)]
    run: [holdObject(held, p)]
    effects: [Known(held)]
  letGo:            # after a lost grasp (a slip) or a failed motion: open the hand, back off
    params: [gripper, p1, p2, here, back, traj, home_traj]   # from where the arm stopped, go to p2
    pre: [At(gripper, p1)]                  # p1 may be `somewhere`: a motion failed half-way
    checks: [currentPose(here), isRetreatPossible(traj, back, here, 0.06)]
    run: [openGripper(gripper), execute(traj), currentPose(here), isMotionPossible(home_traj, here, p2),
          execute(home_traj)]
    verify: [ArmAt(p2)]
    effects: [Empty(gripper), At(gripper, p2), not At(gripper, p1)]
  # --- articulated parts: drawers, cabinet and microwave doors (issue 16).  `part` is what
  # detect_part perceived (face, handle, joint hypothesis); the opening to reach is `slide` m
  # if the part slides (a drawer) and `swing` deg if it swings (a door), so a tree need not
  # know which joint the camera will find.  The check plans the whole motion along
  # the hypothesis; the body moves in segments, re-sensing the part with the camera and
  # re-estimating its joint after each (skills/manipulation/follow.py); the effect is sensed.
  perceivePart:
    params: [part, select, joint]
    run: [detect_part(part, select, joint), updatePartScene(part)]
    effects: [Known(part)]
  openArticulated:
    params: [part, gripper, p1, p2, traj, slide, swing]
    pre: [In(part, gripper), At(gripper, p1)]
    checks: [isPartMotionPossible(traj, p2, part, p1, slide, swing)]
    run: [followPart(part, traj, part, slide, swing)]
    defaults: {slide: 0.3, swing: 70}
    verify: [Opened(part)]
    effects: [Opened(part), not Closed(part), At(gripper, p2), not At(gripper, p1)]
  closeArticulated:
    params: [part, gripper, p1, p2, traj]
    pre: [In(part, gripper), At(gripper, p1)]
    checks: [isPartMotionPossible(traj, p2, part, p1, 0, 0)]
    run: [followPart(part, traj, part, 0, 0)]
    verify: [Closed(part)]
    effects: [Closed(part), not Opened(part), At(gripper, p2), not At(gripper, p1)]
  # A pedestal arm pulling a door by its handle runs out of reach as the handle comes toward
  # it: pulled part of the way and let go, the door is pushed on round from behind its leaf
  # by the closed hand (skills/manipulation/push.py), which moves away from the robot as it
  # goes; the effect is sensed.  withdraw backs the empty hand off what it pushed.
  pushArticulated:
    params: [part, gripper, p1, p2, p3, traj, push, swing]
    pre: [Empty(gripper), At(gripper, p1)]
    checks: [isPushPossible(p2, push, p3, part, swing), isMotionPossible(traj, p1, p2)]
    run: [closeGripper(gripper), execute(traj), pushPart(part, push, part)]
    defaults: {swing: 80}
    verify: [Opened(part)]
    effects: [Opened(part), not Closed(part), At(gripper, p3), not At(gripper, p1)]
  # A door left open is pushed closed the same way from in front of its leaf (its outer face,
  # near the free edge); at its stop it resists, and the contact reflex ends the push there.
  pushClosed:
    params: [part, gripper, p1, p2, p3, traj, push, swing]
    pre: [Empty(gripper), At(gripper, p1)]
    checks: [isPushPossible(p2, push, p3, part, swing), isMotionPossible(traj, p1, p2)]
    run: [closeGripper(gripper), execute(traj), pushPart(part, push, part)]
    defaults: {swing: 0}
    verify: [Closed(part)]
    effects: [Closed(part), not Opened(part), At(gripper, p3), not At(gripper, p1)]
  withdraw:
    params: [gripper, p1, p2, traj, distance]
    pre: [Empty(gripper), At(gripper, p1)]
    checks: [isWithdrawPossible(traj, p2, distance)]
    defaults: {distance: 0.06}
    run: [execute(traj)]
    effects: [At(gripper, p2), not At(gripper, p1)]
  # --- the affordance memory (issue 17): the demonstration retrieved for the task says
  # where to take hold (the part whose handle is nearest the transferred contact) and which
  # joint it moves on; how far is the task's.  The motion follows the part compliantly as
  # openArticulated does, re-estimating the joint from what the part does.
  perceiveAffordance:
    params: [task, affordance, part]
    run: [retrieveAffordance(task, affordance), affordancePart(affordance, part),
          updatePartScene(part)]
    effects: [Known(part)]
  followAffordance:
    params: [part, gripper, p1, p2, traj, slide, swing]
    pre: [In(part, gripper), At(gripper, p1)]
    checks: [isPartMotionPossible(traj, p2, part, p1, slide, swing)]
    run: [followPart(part, traj, part, slide, swing)]
    defaults: {slide: 0.3, swing: 70}
    verify: [Opened(part)]
    effects: [Opened(part), not Closed(part), At(gripper, p2), not At(gripper, p1)]
  letGoPart:        # open the hand on the part's handle and back straight off it (m)
    params: [part, gripper, p1, p2, here, traj, distance]
    pre: [In(part, gripper), At(gripper, p1)]
    checks: [currentPose(here), isRetreatPossible(traj, p2, here, distance)]
    defaults: {distance: 0.08}
    run: [openGripper(gripper), execute(traj)]
    effects: [not In(part, gripper), Empty(gripper), At(gripper, p2), not At(gripper, p1)]
  # --- pick-and-place of free objects (issue 16).  `obj` is what detect_free_object
  # perceived (an upright cylinder and the surface under it), `surface` what detect_surface
  # did (its top rectangle; the spot is its centre).  pick's check plans the whole pick (free
  # motion, approach, lift); the pads must feel the object before it is lifted (graspHeld),
  # then it joins the planning scene (holdPicked).  place's check plans the motion above the
  # spot with the object in the hand, the lowering and the retreat after letting go; the
  # effect is sensed: the object seen upright on the surface, the hand empty.
  perceiveObject:
    params: [obj, surface, select, where]
    run: [detect_free_object(obj, select), detect_surface(surface, where),
          updatePickScene(obj, surface)]
    effects: [Known(obj), Known(surface)]
  pick:
    params: [obj, gripper, p1, grasp, p2, traj, lift]
    pre: [Empty(gripper), At(gripper, p1)]
    checks: [isPickPossible(grasp, traj, lift, p2, obj, p1)]
    run: [openGripper(gripper), execute(traj), closeGripper(gripper), graspHeld(obj, gripper),
          holdPicked(grasp, obj), execute(lift)]
    verify: [In(obj, gripper)]
    effects: [In(obj, gripper), not Empty(gripper), At(gripper, p2), not At(gripper, p1)]
  place:
    params: [obj, surface, gripper, p1, p2, traj, lower, retreat]
    pre: [In(obj, gripper), At(gripper, p1)]
    checks: [isPlacePossible(traj, lower, retreat, p2, obj, surface, p1)]
    run: [execute(traj), execute(lower), openGripper(gripper), releasePlaced(obj),
          execute(retreat)]
    verify: [Placed(obj, surface)]
    effects: [Placed(obj, surface), not In(obj, gripper), Empty(gripper), At(gripper, p2),
              not At(gripper, p1)]
