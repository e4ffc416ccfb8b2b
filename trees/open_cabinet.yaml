# Open the cabinet door (worlds/cabinet.yaml, hinged left or right) past 60 degrees: pull it by
# its handle to 35 degrees (the generic skills and recovery of trees/open_drawer.yaml), let go,
# and push it on to 72 degrees from behind its leaf (trees/subtrees/push_open.yaml), then go
# home.  Pulled all the way, the handle comes toward the pedestal arm until it runs out of
# reach at ~53 degrees; pushed, the hand moves away from it.
task: open_cabinet
description: Open the cabinet door toward the robot past 60 degrees (either hinge side), pulling then pushing.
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
                          - action: openArticulated(part, gripper, pose2, pose3, traj2, 0.30, 35)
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
              name: let go or abort
              children:
                - fallback:
                    name: back off the handle
                    children:
                      - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.08)
                      - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.04)
                      - action: letGoPart(part, gripper, pose3, pose4, here, traj3, 0.02)
                - sequence:
                    children:
                      - retry:
                          times: 3
                          child: {include: {file: subtrees/safe_retreat.yaml}}
                      - skill: abort
                        in: {message: "'letting go of the cabinet handle failed'"}
          - include:
              file: subtrees/push_open.yaml
              params: {start: pose4, swing: 72, what: "'the cabinet door could not be pushed open'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
