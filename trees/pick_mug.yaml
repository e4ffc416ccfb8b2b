# Pick the mug standing on the table up (worlds/shelf.yaml), lift it, put it back down on the
# spot it came from (place on spotUnder's spot: the perceived base centre on its support),
# then go home.  The task the affordance memory records pick demonstrations from (adl-exec
# memory record "pick up the mug"): where the hand closed and the lift are its affordance.
# Structure and recovery as put_mug_on_shelf.yaml: every attempt starts from a safe pose with
# an empty hand (in the planning scene too), perception is retried on its own, three attempts
# re-perceive, replan and re-grasp; the put-back is planned again once if its check fails;
# each phase aborts with its own reason; the cleanup opens the gripper and forgets the held
# object whatever happens.
task: pick_mug
description: Pick the mug up from the table, lift it and put it back where it stood.
triggers: ["pick up the mug", "pick the mug", "pick mug", "please pick up the mug"]
domain: ../domains/adl.yaml
world: ../worlds/shelf.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: pick the mug safely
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
                                      out: {obj: mug}
                                    - skill: detect_surface
                                      in: {select: "'highest'"}
                                      out: {surface: shelf}
                          - skill: updatePickScene
                            in: {obj: mug, surface: shelf}
                          - skill: spotUnder
                            in: {obj: mug}
                            out: {surface: spot}
                          - action: pick(mug, gripper, home, grasp1, pose2, traj1, lift1)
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
                        in: {message: "'the mug could not be picked up'"}
          - fallback:
              name: put the mug back or abort
              children:
                - retry:
                    times: 2
                    name: put back
                    child:
                      action: place(mug, spot, gripper, pose2, pose3, traj2, lower2, retreat2)
                - skill: abort
                  in: {message: "'the mug could not be put back down'"}
          - fallback:
              name: go home or abort
              children:
                - action: moveTo(gripper, pose3, home, traj3)
                - retry:
                    times: 3
                    name: retreat home
                    child: {include: {file: subtrees/safe_retreat.yaml}}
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
