# "pick up the mug" from the affordance memory (issue 17): the same task as trees/pick_mug.yaml,
# with where on the mug the hand closes taken from the retrieved pick demonstration (its
# contact's height as a share of its mug's height, transferred onto the mug seen now:
# affordanceGrasp) instead of the pick check's mid height.  The domain's pick action plans at
# the tuning's height, so the pick is spelt out here as its skills (isPickPossibleAt with the
# transferred height, then pick's run and verify), and so are the put-back (place's) and the
# way home (moveTo's).  Recovery as trees/pick_mug.yaml: three attempts from a safe pose with
# an empty hand, perception and retrieval retried on their own, the put-back planned again
# once; the cleanup opens the gripper and forgets the held object whatever happens.
# (run: adl-exec run "pick up the mug" --trees trees/affordance)
task: affordance_pick_mug
description: Pick the mug up where the most similar demonstration in the affordance memory took hold, lift it and put it back.
triggers: ["pick up the mug", "pick the mug", "pick mug", "please pick up the mug"]
domain: ../../domains/adl.yaml
world: ../../worlds/shelf.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: pick the mug from memory, safely
    child:
      sequence:
        name: pick, put back and go home
        children:
          - fallback:
              name: pick the mug or abort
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
                                      out: {obj: mug}
                                    - skill: detect_surface
                                      in: {select: "'highest'"}
                                      out: {surface: shelf}
                                    - skill: retrieveObjectAffordance
                                      in: {task: "'pick up the mug'", obj: mug}
                                      out: {affordance: affordance}
                                    - skill: affordanceGrasp
                                      in: {affordance: affordance, obj: mug}
                                      out: {grasp_height: share}
                          - skill: updatePickScene
                            in: {obj: mug, surface: shelf}
                          - skill: spotUnder
                            in: {obj: mug}
                            out: {surface: spot}
                          - skill: isPickPossibleAt
                            in: {obj: mug, start: home, height: share}
                            out: {grasp: grasp1, traj: traj1, lift: lift1, end: pose2}
                          - skill: openGripper
                            in: {gripper: gripper}
                          - skill: execute
                            in: {traj: traj1}
                          - skill: closeGripper
                            in: {gripper: gripper}
                          - skill: graspHeld
                            in: {obj: mug, gripper: gripper}
                          - skill: holdPicked
                            in: {grasp: grasp1, obj: mug}
                          - skill: execute
                            in: {traj: lift1}
                          - skill: graspHeld
                            in: {obj: mug, gripper: gripper}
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
                        in: {message: "'the mug could not be picked up'"}
          - fallback:
              name: put the mug back or abort
              children:
                - retry:
                    times: 2
                    name: put back
                    child:
                      sequence:
                        children:
                          - skill: isPlacePossible
                            in: {obj: mug, surface: spot, start: pose2}
                            out: {traj: traj2, lower: lower2, retreat: retreat2, end: pose3}
                          - skill: execute
                            in: {traj: traj2}
                          - skill: execute
                            in: {traj: lower2}
                          - skill: openGripper
                            in: {gripper: gripper}
                          - skill: releasePlaced
                            in: {obj: mug}
                          - skill: execute
                            in: {traj: retreat2}
                          - skill: objectPlaced
                            in: {obj: mug, surface: spot}
                - skill: abort
                  in: {message: "'the mug could not be put back down'"}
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
                  in: {message: "'returning home failed after the mug was put back'"}
    finally:
      sequence:
        name: reset gripper, held object and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: forgetHeld
          - skill: clearAllowedContacts
