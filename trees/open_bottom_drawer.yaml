# Open the bottom drawer of the chest (worlds/drawer_tall.yaml: the chest of worlds/drawer.yaml on a
# 30 cm stand, in reach of the arm): a new task of the family written
# as this tree alone -- trees/open_drawer.yaml with `select: 'bottom'` for detect_part.
task: open_bottom_drawer
description: Open the bottom drawer of a chest toward the robot by 30 cm.
triggers: ["open the bottom drawer", "open bottom drawer", "open the lower drawer"]
domain: ../domains/adl.yaml
world: ../worlds/drawer_tall.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open drawer safely
    child:
      sequence:
        name: open drawer and go home
        children:
          - fallback:
              name: open drawer or abort
              children:
                - retry:
                    times: 3
                    name: attempts
                    child:
                      sequence:
                        name: attempt
                        children:
                          - include: {file: subtrees/safe_retreat.yaml, name: start safe}
                          - retry:
                              times: 3
                              name: perceive
                              child:
                                skill: detect_part
                                in: {select: "'bottom'", joint: "'auto'"}
                                out: {part: part}
                          - skill: updatePartScene
                            in: {part: part}
                          - action: grasp(part, gripper, home, pose2, traj1)
                          - action: openArticulated(part, gripper, pose2, pose3, traj2, 0.30, 70)
                - sequence:
                    name: abort unopened
                    children:
                      - fallback:
                          children:
                            - retry:
                                times: 2
                                child: {include: {file: subtrees/safe_retreat.yaml}}
                            - wait: 0
                      - skill: abort
                        in: {message: "'the drawer could not be opened'"}
          - fallback:
              name: go home or abort
              children:
                - fallback:
                    name: let go and go home
                    children:
                      - sequence:
                          name: let go
                          children:
                            - fallback:
                                name: back off the handle
                                children:
                                  - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.08)
                                  - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.04)
                            - action: moveTo(gripper, pose4, home, traj4)
                      - retry:
                          times: 3
                          name: retreat home
                          child: {include: {file: subtrees/safe_retreat.yaml}}
                - skill: abort
                  in: {message: "'returning home failed after the drawer was opened'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
