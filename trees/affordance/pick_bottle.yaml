# "pick up the bottle" from the affordance memory (issue 17): trees/affordance/pick_mug.yaml
# for the shelf world's bottle (the largest object on the table, as trees/pick_bottle.yaml
# selects it); the grasp height is the retrieved pick demonstration's share of its object's
# height, transferred onto the bottle seen now (affordanceGrasp).
# (run: adl-exec run "pick up the bottle" --trees trees/affordance)
task: affordance_pick_bottle
description: Pick the bottle up where the most similar demonstration in the affordance memory took hold, lift it and put it back.
triggers: ["pick up the bottle", "pick the bottle", "pick bottle", "please pick up the bottle"]
domain: ../../domains/adl.yaml
world: ../../worlds/shelf.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: pick the bottle from memory, safely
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
                          - include: {file: ../subtrees/safe_retreat.yaml, name: start safe}
                          - skill: forgetHeld
                          - retry:
                              times: 3
                              name: perceive and retrieve
                              child:
                                sequence:
                                  children:
                                    - skill: detect_free_object
                                      in: {select: "'largest'"}
                                      out: {obj: bottle}
                                    - skill: detect_surface
                                      in: {select: "'highest'"}
                                      out: {surface: shelf}
                                    - skill: retrieveObjectAffordance
                                      in: {task: "'pick up the bottle'", obj: bottle}
                                      out: {affordance: affordance}
                                    - skill: affordanceGrasp
                                      in: {affordance: affordance, obj: bottle}
                                      out: {grasp_height: share}
                          - skill: updatePickScene
                            in: {obj: bottle, surface: shelf}
                          - skill: spotUnder
                            in: {obj: bottle}
                            out: {surface: spot}
                          - skill: isPickPossibleAt
                            in: {obj: bottle, start: home, height: share}
                            out: {grasp: grasp1, traj: traj1, lift: lift1, end: pose2}
                          - skill: openGripper
                            in: {gripper: gripper}
                          - skill: execute
                            in: {traj: traj1}
                          - skill: closeGripper
                            in: {gripper: gripper}
                          - skill: graspHeld
                            in: {obj: bottle, gripper: gripper}
                          - skill: holdPicked
                            in: {grasp: grasp1, obj: bottle}
                          - skill: execute
                            in: {traj: lift1}
                          - skill: graspHeld
                            in: {obj: bottle, gripper: gripper}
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
                        in: {message: "'the bottle could not be picked up'"}
          - fallback:
              name: put the bottle back or abort
              children:
                - retry:
                    times: 2
                    name: put back
                    child:
                      sequence:
                        children:
                          - skill: isPlacePossible
                            in: {obj: bottle, surface: spot, start: pose2}
                            out: {traj: traj2, lower: lower2, retreat: retreat2, end: pose3}
                          - skill: execute
                            in: {traj: traj2}
                          - skill: execute
                            in: {traj: lower2}
                          - skill: openGripper
                            in: {gripper: gripper}
                          - skill: releasePlaced
                            in: {obj: bottle}
                          - skill: execute
                            in: {traj: retreat2}
                          - skill: objectPlaced
                            in: {obj: bottle, surface: spot}
                - skill: abort
                  in: {message: "'the bottle could not be put back down'"}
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
                  in: {message: "'returning home failed after the bottle was put back'"}
    finally:
      sequence:
        name: reset gripper, held object and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: forgetHeld
          - skill: clearAllowedContacts
