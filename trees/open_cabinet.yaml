# Open the cabinet door (worlds/cabinet.yaml, hinged left or right) by 75 degrees, then let go
# and go home.  The same generic skills and the same recovery as trees/open_drawer.yaml: only
# the world, the part selection and the amount (degrees: a hinged part) differ.
task: open_cabinet
description: Open the cabinet door toward the robot by 75 degrees (either hinge side).
triggers: ["open the cabinet", "open cabinet", "open the cabinet door", "please open the cabinet"]
domain: ../domains/adl.yaml
world: ../worlds/cabinet.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open cabinet safely
    child:
      sequence:
        name: open cabinet and go home
        children:
          - fallback:
              name: open cabinet or abort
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
                                in: {select: "'any'", joint: "'auto'"}
                                out: {part: part}
                          - skill: updatePartScene
                            in: {part: part}
                          - action: grasp(part, gripper, home, pose2, traj1)
                          - action: openArticulated(part, gripper, pose2, pose3, traj2, 0.30, 75)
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
                        in: {message: "'the cabinet could not be opened'"}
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
                  in: {message: "'returning home failed after the cabinet was opened'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
