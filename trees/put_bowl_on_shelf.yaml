# Put the bowl standing on the table on the shelf (worlds/shelf_bowl.yaml), upright, then go
# home: trees/put_mug_on_shelf.yaml with its world, triggers and names changed.  The bowl is
# wider than the hand opens; detect_free_object sees its open top and isPickPossible pinches
# its rim from above (skills/pick/grasp.py). Everything task-specific is here and in the world
# file; the skills are generic (detect_free_object, detect_surface, updatePickScene; pick /
# place / moveTo of domains/adl.yaml).  The target is perceived: the highest horizontal
# surface in view, its top's centre the spot. Recovery as in open_drawer.yaml: every attempt
# starts from a safe pose with an empty hand (in the planning scene too), perception is
# retried on its own, three attempts re-perceive (a bowl the hand nudged is seen where it
# stands now), replan and re-grasp; the place is planned again once, from where the arm stands
# (a failed carry stops it on the way); each phase aborts with its own reason; the cleanup
# opens the gripper and forgets the held object whatever happens.
task: put_bowl_on_shelf
description: Pick the bowl up from the table and put it upright on the shelf.
triggers: ["put the bowl on the shelf", "put bowl on shelf", "place the bowl on the shelf",
           "please put the bowl on the shelf"]
domain: ../domains/adl.yaml
world: ../worlds/shelf_bowl.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: put the bowl on the shelf safely
    child:
      sequence:
        name: pick, place and go home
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
          - include:
              file: subtrees/place_and_go_home.yaml
              params: {obj: bowl, surface: shelf, unplaced: "'the bowl could not be put on the shelf'",
                       unhomed: "'returning home failed after the bowl was placed'"}
    finally:
      sequence:
        name: reset gripper, held object and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: forgetHeld
          - skill: clearAllowedContacts
