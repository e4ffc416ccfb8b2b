# Open the microwave's door (worlds/microwave.yaml) past 60 degrees -- pulled by its handle to
# 35, let go, pushed on to 72 from behind its leaf -- and go home: trees/open_cabinet.yaml with
# another world; the same generic skills, the same recovery.
task: open_microwave
description: Open the microwave door toward the robot past 60 degrees, pulling then pushing.
triggers: ["open the microwave", "open microwave", "open the microwave door", "please open the microwave"]
domain: ../domains/adl.yaml
world: ../worlds/microwave.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  cleanup:
    name: open microwave safely
    child:
      sequence:
        name: open microwave and go home
        children:
          - fallback:
              name: open microwave or abort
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
                        in: {message: "'the microwave could not be opened'"}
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
                        in: {message: "'letting go of the microwave handle failed'"}
          - include:
              file: subtrees/push_open.yaml
              params: {start: pose4, swing: 72, what: "'the microwave door could not be pushed open'"}
    finally:
      sequence:
        name: reset gripper and contacts
        children:
          - skill: openGripper
            in: {gripper: gripper}
          - skill: clearAllowedContacts
