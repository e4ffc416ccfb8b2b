# Pick the bottle standing behind the mug up (worlds/shelf.yaml: the largest object on the
# table), lift it, put it back down on the spot it came from (spotUnder's), then go home.
# trees/pick_mug.yaml with the object selected by size; it records the bottle's pick
# demonstrations (adl-exec memory record "pick up the bottle").  Recovery as pick_mug.yaml.
task: pick_bottle
description: Pick the bottle up from the table, lift it and put it back where it stood.
triggers: ["pick up the bottle", "pick the bottle", "pick bottle", "please pick up the bottle"]
domain: ../domains/adl.yaml
world: ../worlds/shelf.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: pick the bottle safely
    child:
      sequence:
        name: pick, put back and go home
        children:
          - fallback:
              name: pick the bottle or abort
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
                                      in: {select: "'largest'"}
                                      out: {obj: bottle}
                                    - skill: detect_surface
                                      in: {select: "'highest'"}
                                      out: {surface: shelf}
                          - skill: updatePickScene
                            in: {obj: bottle, surface: shelf}
                          - skill: spotUnder
                            in: {obj: bottle}
                            out: {surface: spot}
                          - action: pick(bottle, gripper, home, grasp1, pose2, traj1, lift1)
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
                        in: {message: "'the bottle could not be picked up'"}
          - fallback:
              name: put the bottle back or abort
              children:
                - retry:
                    times: 2
                    name: put back
                    child:
                      action: place(bottle, spot, gripper, pose2, pose3, traj2, lower2, retreat2)
                - skill: abort
                  in: {message: "'the bottle could not be put back down'"}
          - fallback:
              name: go home or abort
              children:
                - action: moveTo(gripper, pose3, home, traj3)
                - retry:
                    times: 3
                    name: retreat home
                    child: {include: {file: subtrees/safe_retreat.yaml}}
                - skill: abort
                  in: {message: "'returning home failed after the bottle was put back'"}
    finally:
      sequence:
        name: reset gripper, held object and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: forgetHeld
          - skill: clearAllowedContacts
