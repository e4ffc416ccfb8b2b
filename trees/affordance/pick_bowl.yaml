# "pick up the bowl" from the affordance memory (issue 17): the same task as
# trees/pick_bowl.yaml, with where round the rim and how deep the hand pinches taken from the
# retrieved pick demonstration (affordanceRimGrasp: as far round from the side facing the
# robot, as deep below the rim) instead of the pick check's nearest-the-robot-first order.
# The domain's pick action plans at the tuning's pinch, so the pick is spelt out here as its
# skills (isRimPickPossibleAt with the transferred pinch, then pick's run and verify), and so
# are the put-back (place's) and the way home (moveTo's).  Recovery as trees/pick_bowl.yaml:
# three attempts from a safe pose with an empty hand, perception and retrieval retried on
# their own, the put-back planned again once; the cleanup opens the gripper and forgets the
# held object whatever happens.
# (run: adl-exec run "pick up the bowl" --trees trees/affordance)
task: affordance_pick_bowl
description: Pick the bowl up where the most similar demonstration in the affordance memory pinched its rim, lift it and put it back.
triggers: ["pick up the bowl", "pick the bowl", "pick bowl", "please pick up the bowl"]
domain: ../../domains/adl.yaml
world: ../../worlds/shelf_bowl.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: pick the bowl from memory, safely
    child:
      sequence:
        name: pick, put back and go home
        children:
          - fallback:
              name: pick the bowl or abort
              children:
                - retry:
                    times: 3
                    name: attempts
                    child:
                      sequence:
                        name: attempt
                        children:
                          - include: {file: ../subtrees/safe_retreat.yaml, name: start safe}
                          - skill: forgetHeld
                          - retry:
                              times: 3
                              name: perceive and retrieve
                              child:
                                sequence:
                                  children:
                                    - skill: detect_free_object
                                      in: {select: "'nearest'"}
                                      out: {obj: bowl}
                                    - skill: detect_surface
                                      in: {select: "'highest'"}
                                      out: {surface: shelf}
                                    - skill: retrieveObjectAffordance
                                      in: {task: "'pick up the bowl'", obj: bowl}
                                      out: {affordance: affordance}
                                    - skill: affordanceRimGrasp
                                      in: {affordance: affordance, obj: bowl}
                                      out: {grasp_height: share, grasp_azimuth: azimuth}
                          - skill: updatePickScene
                            in: {obj: bowl, surface: shelf}
                          - skill: spotUnder
                            in: {obj: bowl}
                            out: {surface: spot}
                          - skill: isRimPickPossibleAt
                            in: {obj: bowl, start: home, height: share, azimuth: azimuth}
                            out: {grasp: grasp1, traj: traj1, lift: lift1, end: pose2}
                          - skill: openGripper
                            in: {gripper: gripper}
                          - skill: execute
                            in: {traj: traj1}
                          - skill: closeGripper
                            in: {gripper: gripper}
                          - skill: graspHeld
                            in: {obj: bowl, gripper: gripper}
                          - skill: holdPicked
                            in: {grasp: grasp1, obj: bowl}
                          - skill: execute
                            in: {traj: lift1}
                          - skill: graspHeld
                            in: {obj: bowl, gripper: gripper}
                - sequence:
                    name: abort unpicked
                    children:
                      - fallback:
                          children:
                            - retry:
                                times: 2
                                child: {include: {file: ../subtrees/safe_retreat.yaml}}
                            - wait: 0
                      - skill: abort
                        in: {message: "'the bowl could not be picked up'"}
          - fallback:
              name: put the bowl back or abort
              children:
                - retry:
                    times: 2
                    name: put back
                    child:
                      sequence:
                        children:
                          - skill: isPlacePossible
                            in: {obj: bowl, surface: spot, start: pose2}
                            out: {traj: traj2, lower: lower2, retreat: retreat2, end: pose3}
                          - skill: execute
                            in: {traj: traj2}
                          - skill: execute
                            in: {traj: lower2}
                          - skill: openGripper
                            in: {gripper: gripper}
                          - skill: releasePlaced
                            in: {obj: bowl}
                          - skill: execute
                            in: {traj: retreat2}
                          - skill: objectPlaced
                            in: {obj: bowl, surface: spot}
                - skill: abort
                  in: {message: "'the bowl could not be put back down'"}
          - fallback:
              name: go home or abort
              children:
                - sequence:
                    children:
                      - skill: isMotionPossible
                        in: {start: pose3, goal: home}
                        out: {traj: traj3}
                      - skill: execute
                        in: {traj: traj3}
                - retry:
                    times: 3
                    name: retreat home
                    child: {include: {file: ../subtrees/safe_retreat.yaml}}
                - skill: abort
                  in: {message: "'returning home failed after the bowl was put back'"}
    finally:
      sequence:
        name: reset gripper, held object and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: forgetHeld
          - skill: clearAllowedContacts
