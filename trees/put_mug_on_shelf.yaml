# Put the mug standing on the table on the shelf (worlds/shelf.yaml), upright, then go home.
# Everything task-specific is here and in the world file; the skills are generic
# (detect_free_object, detect_surface, updatePickScene; pick / place / moveTo of
# domains/adl.yaml).  The target is perceived: the highest horizontal surface in view, its
# top's centre the spot. Recovery as in open_drawer.yaml: every attempt starts from a safe
# pose with an empty hand (in the planning scene too), perception is retried on its own, three
# attempts re-perceive (a mug the hand nudged is seen where it stands now), replan and re-grasp;
# the place is planned again once, from where the arm stands (a failed carry stops it
# on the way); each phase aborts with its own reason; the cleanup opens the gripper and
# forgets the held object whatever happens.
task: put_mug_on_shelf
description: Pick the mug up from the table and put it upright on the shelf.
triggers: ["put the mug on the shelf", "put mug on shelf", "place the mug on the shelf",
           "please put the mug on the shelf"]
domain: ../domains/adl.yaml
world: ../worlds/shelf.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: put the mug on the shelf safely
    child:
      sequence:
        name: pick, place and go home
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
          - include:
              file: subtrees/place_and_go_home.yaml
              params: {obj: mug, surface: shelf, unplaced: "'the mug could not be put on the shelf'",
                       unhomed: "'returning home failed after the mug was placed'"}
    finally:
      sequence:
        name: reset gripper, held object and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: forgetHeld
          - skill: clearAllowedContacts
