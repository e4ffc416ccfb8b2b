# Pick the bowl standing on the table up (worlds/shelf_bowl.yaml: wider than the hand opens,
# so isPickPossible pinches its rim from above), lift it, put it back down on the spot it came
# from (place on spotUnder's spot: the perceived base centre on its support), then go home.
# The task the affordance memory records rim-pinch demonstrations from (adl-exec memory
# record "pick up the bowl"): where round the rim and how deep the hand closed, and the lift.
# Structure and recovery as pick_mug.yaml: every attempt starts from a safe pose with an empty
# hand (in the planning scene too), perception is retried on its own, three attempts
# re-perceive, replan and re-grasp; the put-back is planned again once if its check fails;
# each phase aborts with its own reason; the cleanup opens the gripper and forgets the held
# object whatever happens.
task: pick_bowl
description: Pick the bowl up from the table, lift it and put it back where it stood.
triggers: ["pick up the bowl", "pick the bowl", "pick bowl", "please pick up the bowl"]
domain: ../domains/adl.yaml
world: ../worlds/shelf_bowl.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: pick the bowl safely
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
                          - include: {file: subtrees/safe_retreat.yaml, name: start safe}
                          - skill: forgetHeld
                          - retry:
                              times: 3
                              name: perceive
                              child:
                                sequence:
                                  children:
                                    - skill: detect_free_object
                                      in: {select: "'nearest'"}
                                      out: {obj: bowl}
                                    - skill: detect_surface
                                      in: {select: "'highest'"}
                                      out: {surface: shelf}
                          - skill: updatePickScene
                            in: {obj: bowl, surface: shelf}
                          - skill: spotUnder
                            in: {obj: bowl}
                            out: {surface: spot}
                          - action: pick(bowl, gripper, home, grasp1, pose2, traj1, lift1)
                - sequence:
                    name: abort unpicked
                    children:
                      - fallback:
                          children:
                            - retry:
                                times: 2
                                child: {include: {file: subtrees/safe_retreat.yaml}}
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
                      action: place(bowl, spot, gripper, pose2, pose3, traj2, lower2, retreat2)
                - skill: abort
                  in: {message: "'the bowl could not be put back down'"}
          - fallback:
              name: go home or abort
              children:
                - action: moveTo(gripper, pose3, home, traj3)
                - retry:
                    times: 3
                    name: retreat home
                    child: {include: {file: subtrees/safe_retreat.yaml}}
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
