# Put the box (a packet) standing on the table on the shelf (worlds/shelf_box.yaml), upright,
# then go home: put_mug_on_shelf.yaml with the box found by detect_box (a rectangle fitted to
# its top and sides in depth) and grasped across its narrower side.
# Everything task-specific is here and in the world file; the skills are generic
# (detect_free_object, detect_surface, updatePickScene; pick / place / moveTo of
# domains/adl.yaml).  The target is perceived: the highest horizontal surface in view, its
# top's centre the spot. Recovery as in open_drawer.yaml: every attempt starts from a safe
# pose with an empty hand (in the planning scene too), perception is retried on its own, three
# attempts re-perceive (a mug the hand nudged is seen where it stands now), replan and re-grasp;
# the place is planned again once, from where the arm stands (a failed carry stops it
# on the way); each phase aborts with its own reason; the cleanup opens the gripper and
# forgets the held object whatever happens.
task: put_box_on_shelf
description: Pick the box up from the table and put it upright on the shelf.
triggers: ["put the box on the shelf", "put box on shelf", "place the box on the shelf",
           "please put the box on the shelf"]
domain: ../domains/adl.yaml
world: ../worlds/shelf_box.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: put the box on the shelf safely
    child:
      sequence:
        name: pick, place and go home
        children:
          - fallback:
              name: pick the box or abort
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
                                    - skill: detect_box
                                      in: {select: "'nearest'"}
                                      out: {obj: box}
                                    - skill: detect_surface
                                      in: {select: "'highest'"}
                                      out: {surface: shelf}
                          - skill: updatePickScene
                            in: {obj: box, surface: shelf}
                          - action: pick(box, gripper, home, grasp1, pose2, traj1, lift1)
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
                        in: {message: "'the box could not be picked up'"}
          - include:
              file: subtrees/place_and_go_home.yaml
              params: {obj: box, surface: shelf, unplaced: "'the box could not be put on the shelf'",
                       unhomed: "'returning home failed after the box was placed'"}
    finally:
      sequence:
        name: reset gripper, held object and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: forgetHeld
          - skill: clearAllowedContacts
